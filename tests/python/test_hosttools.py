"""End-to-end tests of the host tools (imuq stream/log/send/plot/ports) against the device emulator over a real
pty and over socket://: link dying mid-frame, exact sequence gaps, device reset, garbage input, clear errors."""
from __future__ import annotations

import errno
import io
import json
import os
import re
import signal
import struct
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import List

import numpy as np
import pytest
from clirun import default_signals
import serial

from devemu import DeviceEmulator
from imuq import protocol as P
from imuq.log import FlightLog
from imuq.plot import plot_flight, read_csv, save_plot
from imuq.transport import _explain_open_error

ROOT = Path(__file__).resolve().parents[2]


def imuq(*args: str, timeout: float = 30.0) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(ROOT / "host"))
    return subprocess.run([sys.executable, "-m", "imuq.cli", *args], capture_output=True, text=True,
                          timeout=timeout, env=env)


def data_rows(path: Path) -> List[List[str]]:
    lines = path.read_text().splitlines()
    body = [ln for ln in lines if not ln.startswith("#")]
    return [ln.split(",") for ln in body[1:]]


# ---- log ---------------------------------------------------------------------------------------------------
def test_log_keeps_every_record_when_the_link_dies_mid_frame(tmp_path: Path) -> None:
    out = tmp_path / "flight.csv"
    with DeviceEmulator(rate_hz=500, mask=P.SEL_ORIENTATION | P.SEL_RAW, close_after=400,
                        hold_until_host=True) as emu:
        r = imuq("log", emu.path, "-o", str(out), "--raw", "--timeout", "3")
        sent, last, written = emu.sent_orientation, emu.last_orientation_seq, emu.orientation_seqs
    assert r.returncode == 3, r.stderr
    assert "lost" in r.stderr and "disconnected" in r.stderr
    text = out.read_text()
    assert text.endswith("\n")
    assert "# hello: board=emu fw=1.2.3" in text
    assert "t,qw,qx,qy,qz,flags,seq" in text
    rows = data_rows(out)
    assert f"holds the {len(rows)} complete records" in r.stderr
    assert all(len(r_) == 7 for r_ in rows)
    # the emulator streams once the tool has asked (QUERY): every record up to the last complete frame before the
    # link died is there, in order
    seqs = [int(r_[6]) for r_ in rows]
    assert sent == 400 and seqs[-1] == last and len(rows) == 400
    assert seqs == written and "# lost" not in out.read_text()
    # values are exact: Q16 recovered bit for bit, t in microseconds
    for row in rows[:: 37]:
        n = round(float(row[0]) * 1e6) // 2000
        assert row[0] == f"{n * 2000 // 1000000}.{n * 2000 % 1000000:06d}"
        assert round(float(row[1]) * 65536) == round(np.cos(0.25 * n / 500) * 65536)
        assert round(float(row[4]) * 65536) == round(np.sin(0.25 * n / 500) * 65536)
    raw = data_rows(out.with_name("flight.raw.csv"))
    # sample 401's raw frame went out complete before its orientation frame was cut
    assert len(raw) in (len(rows) + 1, len(rows) + 2)
    assert [int(x) for x in raw[-1][7:]] == [401 * 2000, 10, -20, 2048, 401, -3, 4]
    assert all(len(r_) == 14 for r_ in raw)


def test_log_reports_device_reset_and_duration(tmp_path: Path) -> None:
    out = tmp_path / "f.csv"
    with DeviceEmulator(rate_hz=400, reset_after=100, hold_until_host=True) as emu:
        t0 = time.monotonic()
        r = imuq("log", emu.path, "-o", str(out), "--duration", "1.5")
        seconds = time.monotonic() - t0
    assert r.returncode == 0, r.stderr
    assert seconds >= 1.5
    assert "device reset noticed" in r.stderr
    assert "device resets 1" in r.stderr
    text = out.read_text()
    assert "# device reset: hello: board=emu" in text
    rows = data_rows(out)
    body = [ln for ln in text.splitlines() if not ln.startswith("#")][1:]
    i_reset = text.splitlines().index(next(ln for ln in text.splitlines() if ln.startswith("# device reset")))
    after = [ln for ln in text.splitlines()[i_reset:] if not ln.startswith("#")]
    assert len(rows) == len(body) >= 100 and after  # records before and after the reset
    assert all(len(r_) == 7 for r_ in rows)


def test_unwritable_output_fails_before_the_link_opens(tmp_path: Path) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("x")
    r = imuq("log", "/dev/does-not-exist", "-o", str(blocker / "sub" / "f.csv"))
    assert r.returncode == 2
    assert "cannot write" in r.stderr and "does-not-exist" not in r.stderr
    assert "Traceback" not in r.stderr


def test_ctrl_c_ends_the_log_cleanly(tmp_path: Path) -> None:
    out = tmp_path / "f.csv"
    env = dict(os.environ, PYTHONPATH=str(ROOT / "host"))
    with DeviceEmulator(rate_hz=300) as emu:
        p = subprocess.Popen([sys.executable, "-m", "imuq.cli", "log", emu.path, "-o", str(out)],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
                             preexec_fn=default_signals)
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline and (not out.exists() or len(data_rows(out)) < 50):
            time.sleep(0.05)
        p.send_signal(signal.SIGINT)
        _, err = p.communicate(timeout=10)
    assert p.returncode == 0, err
    assert "Traceback" not in err
    rows = data_rows(out)
    assert f"wrote {len(rows)} records" in err
    assert out.read_text().endswith("\n")


# ---- stream ------------------------------------------------------------------------------------------------
def test_jsonl_consumer_and_exact_sequence_gaps() -> None:
    # the device numbers from 65000 at 500 Hz; drops after the host has connected: 3 frames at 65400..65402,
    # 4 across the 16-bit wrap (65534, 65535, 0, 1) and 1 at 40
    # The tool is stopped with Ctrl-C once it has printed a record well past the wrap (not after a fixed time: on a
    # loaded machine the paced emulator and the tool get little CPU).
    drops = {65400, 65401, 65402, 65534, 65535, 0, 1, 40}
    with DeviceEmulator(rate_hz=500, drop_seqs=drops, first_seq=65000, hold_until_host=True) as emu:
        env = dict(os.environ, PYTHONPATH=str(ROOT / "host"))
        p = subprocess.Popen([sys.executable, "-m", "imuq.cli", "stream", emu.path, "--jsonl", "--duration", "60"],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
                             preexec_fn=default_signals)
        lines: List[str] = []
        timer = threading.Timer(30, p.kill)  # a hung tool fails the test instead of hanging it
        timer.start()
        try:
            assert p.stdout is not None
            for ln in p.stdout:
                lines.append(ln.rstrip("\n"))
                if 100 <= json.loads(ln)["seq"] < 60000:
                    p.send_signal(signal.SIGINT)
                    break
            rest, err = p.communicate(timeout=20)
        finally:
            timer.cancel()
        lines += rest.splitlines()
    r = subprocess.CompletedProcess(p.args, p.returncode, "\n".join(lines), err)
    assert r.returncode == 0, r.stderr
    recs = [json.loads(ln) for ln in r.stdout.splitlines()]
    assert recs[0]["seq"] == 65003  # after the ACK, HELLO and STATUS answering the tool's QUERY
    assert len(recs) > 500
    for rec in recs:
        assert set(rec) >= {"t", "t_us", "seq", "qw", "qx", "qy", "qz", "roll", "pitch", "yaw", "flags"}
        assert abs(rec["qw"] ** 2 + rec["qz"] ** 2 - 1) < 1e-3
        assert abs(rec["yaw"] - np.degrees(0.5 * rec["t_us"] / 1e6)) < 0.01
    ts = [rec["t_us"] for rec in recs]
    assert ts == sorted(ts)
    assert "3 frames lost before seq 65403" in r.stderr
    assert "4 frames lost before seq 2" in r.stderr
    assert "1 frames lost before seq 41" in r.stderr
    assert "lost 8 in 3 gaps" in r.stderr
    seqs = [rec["seq"] for rec in recs]
    assert 65533 in seqs and 2 in seqs and 65401 not in seqs and 0 not in seqs


def test_stream_over_socket_url() -> None:
    with DeviceEmulator(rate_hz=200, transport="tcp") as emu:
        r = imuq("stream", emu.path, "--jsonl", "--duration", "0.8")
    assert r.returncode == 0, r.stderr
    assert len(r.stdout.splitlines()) > 20  # 160 at 200 Hz on an idle machine


def test_live_view_renders() -> None:
    with DeviceEmulator(rate_hz=200, mask=P.SEL_ORIENTATION | P.SEL_STATUS) as emu:
        r = imuq("stream", emu.path, "--duration", "1.5")
    assert r.returncode == 0, r.stderr
    assert "roll" in r.stdout and "CRC errors" in r.stdout and "board=emu" in r.stdout
    assert "sensor ok" in r.stdout


def test_live_view_shows_link_down_and_reconnections() -> None:
    from rich.console import Console

    from imuq.live import LiveState, render
    from imuq.session import LinkLost, Reconnected

    def screen(state: LiveState) -> str:
        con = Console(width=120, record=True, file=io.StringIO())
        con.print(render(state, P.Receiver(), 0.0, "socket://x", 1.0))
        return con.export_text()

    st = LiveState()
    assert "reconnections" not in screen(st)
    st.update(LinkLost("link to socket://x lost: device disconnected"))
    text = screen(st)
    assert "DOWN, reconnecting" in text and "link to socket://x lost: device disconnected" in text
    st.update(Reconnected(1.2, 1))
    text = screen(st)
    assert re.search(r"reconnections\s+1\s+link\s+up", text) and "DOWN" not in text


@pytest.mark.parametrize("kind,needle", [("binary", "no valid imuq frame: wrong baud rate"),
                                         ("nmea", "another protocol")])
def test_garbage_is_reported_clearly(kind: str, needle: str) -> None:
    with DeviceEmulator(rate_hz=200, garbage=kind) as emu:
        r = imuq("stream", emu.path, "--jsonl", "--duration", "10")
    assert r.returncode == 4, r.stderr
    assert needle in r.stderr
    assert "Traceback" not in r.stderr


def test_text_mode_device_is_recognised() -> None:
    with DeviceEmulator(rate_hz=500, text_mode=True) as emu:
        r = imuq("log", emu.path, "-o", os.devnull, "--duration", "10")
    assert r.returncode == 4
    assert "text mode" in r.stderr and "text off" in r.stderr


def test_silent_device_times_out_clearly() -> None:
    with DeviceEmulator(rate_hz=200, streaming=False) as emu:
        r = imuq("stream", emu.path, "--jsonl", "--timeout", "1")
    assert r.returncode == 3
    assert "no data from" in r.stderr and "imuq send" in r.stderr


# ---- send --------------------------------------------------------------------------------------------------
def test_send_commands() -> None:
    with DeviceEmulator(rate_hz=100) as emu:
        r = imuq("send", emu.path, "rate", "250")
        assert r.returncode == 0 and "ok: SET_RATE 250" in r.stdout, r.stderr
        assert emu.rate_hz == 250
        r = imuq("send", emu.path, "frames", "orientation,raw,status")
        assert r.returncode == 0, r.stderr
        assert emu.mask == P.SEL_ORIENTATION | P.SEL_RAW | P.SEL_STATUS
        r = imuq("send", emu.path, "query")
        assert r.returncode == 0, r.stderr
        assert "hello: board=emu fw=1.2.3" in r.stdout and "status: sensor ok" in r.stdout
        r = imuq("send", emu.path, "calibrate", "1500")
        assert r.returncode == 0 and P.Calibrate(1500) in emu.commands
        r = imuq("send", emu.path, "stop")
        assert r.returncode == 0 and not emu.streaming
        r = imuq("send", emu.path, "start")
        assert r.returncode == 0 and emu.streaming
        r = imuq("send", emu.path, "reset")
        assert r.returncode == 0 and "device rebooted: board=emu" in r.stdout, r.stdout + r.stderr
        r = imuq("send", emu.path, "rate", "5000")
        assert r.returncode == 2 and "device refused SET_RATE: bad argument" in r.stderr
        r = imuq("send", emu.path, "text", "on")
        assert r.returncode == 0 and emu.text_mode
        # a device in text mode answers with '# ack 0x<type> result <n>' lines: commands still work, and
        # 'text off' gets it back to binary frames (no "text mode" protocol-mismatch error on the way)
        r = imuq("send", emu.path, "rate", "300")
        assert r.returncode == 0 and "ok: SET_RATE 300" in r.stdout and emu.rate_hz == 300, r.stderr
        r = imuq("send", emu.path, "rate", "5000")
        assert r.returncode == 2 and "device refused SET_RATE: bad argument" in r.stderr
        r = imuq("send", emu.path, "text", "off")
        assert r.returncode == 0 and "ok: SET_TEXT_MODE off" in r.stdout and not emu.text_mode, r.stderr


def test_send_argument_errors() -> None:
    r = imuq("send", "loop://", "rate", "fast")
    assert r.returncode == 2 and "HZ must be an integer" in r.stderr
    r = imuq("send", "loop://", "frames", "orientation,bogus")
    assert r.returncode == 2 and "unknown frame kind" in r.stderr
    r = imuq("send", "loop://", "start")  # loop:// echoes our own command back: the host hearing itself
    assert r.returncode == 4 and "sends back the host's own commands" in r.stderr


# ---- transport errors --------------------------------------------------------------------------------------
def test_missing_port() -> None:
    r = imuq("stream", "/dev/ttyIMUQ-none", "--jsonl")
    assert r.returncode == 3 and "does not exist" in r.stderr and "imuq ports" in r.stderr
    assert "Traceback" not in r.stderr


def test_nothing_listening_on_socket() -> None:
    import socket
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    r = imuq("stream", f"socket://127.0.0.1:{port}", "--jsonl")
    assert r.returncode == 3 and "connection refused" in r.stderr


def test_port_busy() -> None:
    with DeviceEmulator(rate_hz=100) as emu:
        holder = serial.Serial(emu.path, exclusive=True)
        try:
            r = imuq("stream", emu.path, "--jsonl", "--duration", "1")
        finally:
            holder.close()
    assert r.returncode == 3 and "busy" in r.stderr, r.stderr


def test_permission_denied_message() -> None:
    # root cannot be denied a file here, so check the mapping of the error pyserial raises
    exc = serial.SerialException(errno.EACCES, "could not open port /dev/ttyACM0: [Errno 13] Permission denied")
    msg = _explain_open_error("/dev/ttyACM0", exc)
    assert "permission denied" in msg and "dialout" in msg


def test_ports_lists_or_says_none() -> None:
    r = imuq("ports")
    assert r.returncode == 0 and r.stdout.strip()


# ---- plot --------------------------------------------------------------------------------------------------
def _png_size(path: Path) -> tuple:
    head = path.read_bytes()[:24]
    assert head[:8] == b"\x89PNG\r\n\x1a\n" and head[12:16] == b"IHDR"
    return struct.unpack(">II", head[16:24])


def test_plot_png_and_axes(tmp_path: Path) -> None:
    log = tmp_path / "flight.csv"
    fl = FlightLog(log)
    fl.start(P.Hello(board="emu"), "test")
    seq = 0
    for n in range(1000):
        seq += 1 if n != 500 else 6  # 5 frames lost at n = 500
        if n == 500:  # what the Receiver reports for that jump (raw/status frames share seq numbers)
            fl.add(P.SequenceGap(expected=(seq - 5) & 0xFFFF, got=seq & 0xFFFF, lost=5))
        a = 0.002 * n
        fl.add(P.Orientation(n * 5000, round(np.cos(a / 2) * 65536), 0, 0, round(np.sin(a / 2) * 65536), 1,
                             seq=seq & 0xFFFF))
    fl.close()
    truth = tmp_path / "truth.csv"
    t = np.arange(0, 5.0, 0.001)
    a = 0.4 * t + 0.01
    np.savetxt(truth, np.column_stack([t, np.cos(a / 2), 0 * t, 0 * t, np.sin(a / 2)]), delimiter=",",
               header="t,qw,qx,qy,qz", comments="")
    fig = plot_flight(read_csv(log), read_csv(truth))
    titles = [ax.get_title() for ax in fig.axes]
    assert [tt.split(" (")[0].split(":")[0] for tt in titles[:3]] == \
        ["roll / pitch / yaw", "quaternion components", "output rate"]
    # the error is a constant 0.01 rad = 0.573 deg heading offset: every figure says which error it is
    err = next(tt for tt in titles if tt.startswith("error vs truth"))
    assert "inclination RMS 0.000 deg" in err and "heading-aligned total RMS 0.000 deg" in err
    assert "unaligned total RMS 0.573 deg" in err
    # the rate/drops axis carries the 5 lost frames (per second, over the bins' widths)
    drops_ax = fig.axes[4]
    values, edges, _ = drops_ax.patches[0].get_data()
    assert np.sum(values * np.diff(edges)) == pytest.approx(5)
    out = tmp_path / "flight.png"
    r = imuq("plot", str(log), "-o", str(out), "--truth", str(truth))
    assert r.returncode == 0, r.stderr
    assert _png_size(out) == (1100, 1100)
    r = imuq("plot", str(log), "-o", str(tmp_path / "p3.png"))
    assert r.returncode == 0 and _png_size(tmp_path / "p3.png") == (1100, 840)
    fig2 = save_plot(log, tmp_path / "p4.png")
    assert len(fig2.axes) == 4  # 3 panels + the twin drops axis


def test_plot_errors(tmp_path: Path) -> None:
    r = imuq("plot", str(tmp_path / "none.csv"), "-o", str(tmp_path / "x.png"))
    assert r.returncode == 2 and "cannot read" in r.stderr
    bad = tmp_path / "bad.csv"
    bad.write_text("a,b\n1,2\n")
    r = imuq("plot", str(bad), "-o", str(tmp_path / "x.png"))
    assert r.returncode == 2 and "no column 't'" in r.stderr
