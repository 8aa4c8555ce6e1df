"""The host against hostile devices, files and peers (issue 23, rows 5-14; the view's rows 1-4 and 9:
test_view_security.py and tests/browser): device strings are data, inputs are bounded and read once, outputs keep
what they replace, MAVLink peers that go away end the command."""
from __future__ import annotations

import os
import socket
import subprocess
import sys
import threading
from pathlib import Path
from typing import List, Optional, Tuple

import pytest
from clirun import default_signals

from imuq import protocol as P

ROOT = Path(__file__).resolve().parents[2]
ENV = dict(os.environ, PYTHONPATH=str(ROOT / "host"))


def imuq(*args: str, timeout: float = 60, **kw: object) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "imuq.cli", *args], capture_output=True, timeout=timeout, env=ENV,
                          **kw)  # type: ignore[call-overload]


class ScriptedDevice:
    """A TCP 'device' that sends the given bytes to the first host that connects, once that host has sent its
    first command, then closes the link."""

    def __init__(self, data: bytes) -> None:
        self.data = data
        self.sock = socket.socket()
        self.sock.bind(("127.0.0.1", 0))
        self.sock.listen(1)
        self.url = f"socket://127.0.0.1:{self.sock.getsockname()[1]}"
        self.thread = threading.Thread(target=self._serve, daemon=True)
        self.thread.start()

    def _serve(self) -> None:
        conn, _ = self.sock.accept()
        with conn:
            conn.settimeout(3)
            try:
                conn.recv(64)  # the host's first command (QUERY): it listens now (it drops what came before)
            except OSError:
                pass
            conn.sendall(self.data)
            try:
                conn.shutdown(socket.SHUT_WR)
                conn.settimeout(2)
                conn.recv(1 << 16)
            except OSError:
                pass

    def close(self) -> None:
        self.sock.close()


def device_bytes(board: str, texts: List[str], n: int = 50) -> bytes:
    out = P.encode_message(P.Hello(fw_major=1, board=board, sample_rate_hz=100, output_rate_hz=100), 0)
    seq = 1
    for k in range(n):
        if k == 10:
            for t in texts:
                out += P.encode_message(P.Text(t), seq)
                seq += 1
        out += P.encode_message(P.Orientation(10_000 * (k + 1), 65536, 0, 0, 0, flags=1), seq)
        seq += 1
    return out


EVIL_BOARD = "x\n1.000000,1,0,0,0,0,0"  # a newline and a forged row
EVIL_TEXTS = ["\x1b[2J\x1b[H\x1b]0;pwned\x07clear", "cr\rlf\nrow 2.0,1,0,0,0,0,0", "rtl \u202eevil\u2028x"]


def test_a_board_name_with_a_newline_does_not_forge_a_log_row(tmp_path: Path) -> None:
    """Row 5: the board name went raw into '# hello:', a forged data row; plot/replay/eval refused the file."""
    dev = ScriptedDevice(device_bytes(EVIL_BOARD, EVIL_TEXTS))
    out = tmp_path / "flight.csv"
    try:
        r = imuq("log", dev.url, "-o", str(out), "--timeout", "2")
    finally:
        dev.close()
    assert r.returncode == 3, r.stderr  # the link closes: status 3
    text = out.read_text()
    rows = [ln for ln in text.splitlines() if not ln.startswith("#")]
    assert rows[0] == "t,qw,qx,qy,qz,flags,seq" and len(rows) == 51
    assert "# hello: board=x\\x0a1.000000,1,0,0,0,0,0 fw=" in text
    assert all(ord(c) >= 32 for ln in text.splitlines() for c in ln), "a control character in the log"
    assert "\u202e" not in text and "\\u202e" in text and "\\x1b[2J" in text
    r = imuq("eval", str(out), str(out))
    assert r.returncode == 0, r.stderr  # the log reads back: 50 records, no forged one


def test_device_text_cannot_drive_the_terminal(tmp_path: Path) -> None:
    """Row 6: TEXT's ESC sequences (clear screen, colours, the window title) reached the terminal."""
    dev = ScriptedDevice(device_bytes("emu", EVIL_TEXTS))
    try:
        r = imuq("stream", dev.url, "--timeout", "2")
    finally:
        dev.close()
    assert b"\x1b" not in r.stdout + r.stderr and b"\x07" not in r.stdout + r.stderr
    assert b"\xe2\x80\xae" not in r.stdout + r.stderr  # U+202E


def test_clean_escapes_controls_and_bounds_length() -> None:
    from imuq.devtext import clean
    assert clean("plain text, äöü, 角度") == "plain text, äöü, 角度"
    assert clean("a\x1b[31mb\x00\x7f\x9b") == "a\\x1b[31mb\\x00\\x7f\\x9b"
    assert clean("\u202e\u200b\u2028\ud800") == "\\u202e\\u200b\\u2028\\ud800"
    assert clean("y" * 1000, limit=10) == "y" * 10 + "...(+990)"


class GroundStation:
    """A TCP ground station (imuq mavlink --out tcp:... connects to it) that reads `keep` bytes of each connection
    and then closes it; `accepts` connections in all."""

    def __init__(self, keep: int, accepts: int = 1) -> None:
        self.sock = socket.socket()
        self.sock.bind(("127.0.0.1", 0))
        self.sock.listen(2)
        self.port = self.sock.getsockname()[1]
        self.keep, self.accepts = keep, accepts
        self.got: List[int] = []
        self.thread = threading.Thread(target=self._serve, daemon=True)
        self.thread.start()

    def _serve(self) -> None:
        for _ in range(self.accepts):
            try:
                conn, _ = self.sock.accept()
            except OSError:
                return
            n = 0
            with conn:
                while n < self.keep:
                    b = conn.recv(4096)
                    if not b:
                        break
                    n += len(b)
            self.got.append(n)

    def close(self) -> None:
        self.sock.close()


def test_mavlink_ends_with_one_line_when_the_tcp_ground_station_goes_away() -> None:
    """Row 10: 549 'Connection reset' lines, kept running, exit 0."""
    from devemu import DeviceEmulator
    gcs = GroundStation(keep=2000)
    try:
        with DeviceEmulator(rate_hz=200, transport="tcp", close_after=3000) as emu:
            r = imuq("mavlink", emu.path, "--out", f"tcp:127.0.0.1:{gcs.port}", "--timeout", "3", timeout=60)
    finally:
        gcs.close()
    err = r.stderr.decode()
    assert r.returncode == 3, err
    assert "Connection reset" not in r.stdout.decode() + err and "EOF on TCP" not in r.stdout.decode()
    lines = [ln for ln in err.splitlines() if "error" in ln]
    assert len(lines) == 1 and "the ground station closed the connection" in lines[0], err
    assert gcs.got and gcs.got[0] >= 2000


def test_mavlink_reconnect_waits_for_the_ground_station() -> None:
    from devemu import DeviceEmulator
    gcs = GroundStation(keep=2000, accepts=2)
    try:
        with DeviceEmulator(rate_hz=200, transport="tcp") as emu:
            r = imuq("mavlink", emu.path, "--out", f"tcp:127.0.0.1:{gcs.port}", "--timeout", "3", "--reconnect",
                     "--duration", "5", timeout=60)
    finally:
        gcs.close()
    err = r.stderr.decode()
    assert err.count("the ground station went away") >= 1 and "back after" in err, err
    assert r.returncode == 0 and len(gcs.got) == 2 and "messages not sent while the ground station was away" in err
    assert "Connection reset" not in r.stdout.decode() + err


@pytest.mark.parametrize("out,what", [("udpout:127.0.0.1:99999", "the port must be a number 1..65535"),
                                      ("udpout:127.0.0.1:0", "the port must be a number 1..65535"),
                                      ("udpout:127.0.0.1:1_000", "the port must be a number 1..65535"),
                                      ("tcp:127.0.0.1", "give tcp:HOST:PORT"),
                                      ("udpout:no-such-host.invalid:14550", "does not resolve")])
def test_mavlink_outputs_are_checked_before_sending(out: str, what: str) -> None:
    """Row 10: udpout:...:99999 was an internal error (rc 70); an unresolvable host rc 0 at 6 Hz."""
    r = imuq("mavlink", "loop://", "--out", out, "--timeout", "1", timeout=30)
    err = r.stderr.decode()
    assert r.returncode == 2 and err.count("\n") == 1 and what in err, err


_PROBE = ("import json,resource,subprocess,sys;c=json.loads(sys.argv[1]);"
          "p=subprocess.run(c,capture_output=True,text=True,timeout=120);"
          "print(json.dumps([p.returncode,p.stderr,resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss]))")


def _run_measured(*args: str) -> Tuple[int, str, int]:
    """(status, stderr, peak RSS in KiB) of `imuq ARGS`, measured by a small fresh Python that runs it (a child
    forked from this test process would count this process's pages in its peak)."""
    import json
    p = subprocess.run([sys.executable, "-c", _PROBE, json.dumps([sys.executable, "-m", "imuq.cli", *args])],
                       capture_output=True, text=True, timeout=180, env=ENV)
    assert p.returncode == 0, p.stderr
    rc, err, rss = json.loads(p.stdout)
    return rc, err, rss


def test_a_file_without_newlines_is_refused_in_bounded_memory(tmp_path: Path) -> None:
    """Row 7: a 3 GB sparse file took 6.4 GB and 61 s before the error (the pre-scans read whole 'lines')."""
    sparse = tmp_path / "sparse.csv"
    with open(sparse, "wb") as f:
        f.truncate(1 << 30)  # 1 GiB of NUL bytes, no newline (sparse: no disk used)
    for cmd in (("replay", str(sparse), "-o", str(tmp_path / "o.csv")), ("eval", str(sparse), str(sparse)),
                ("plot", str(sparse), "-o", str(tmp_path / "p.png"))):
        rc, err, rss = _run_measured(*cmd)
        assert rc == 2 and "a line longer than 1048576 bytes" in err and err.count("\n") == 1, (cmd, err)
        assert rss < 400 * 1024, f"{cmd[0]}: {rss} KiB"
    rc, err, rss = _run_measured("replay", "/dev/zero", "-o", str(tmp_path / "z.csv"))
    assert rc == 2 and "/dev/zero:1: a line longer than" in err and rss < 400 * 1024


def test_pipes_and_fifos_are_read_once(tmp_path: Path) -> None:
    """Row 8: a named FIFO hung; <(cat imu.csv) reported a wrong header (the pre-scan had consumed it)."""
    imu, truth = tmp_path / "imu.csv", tmp_path / "truth.csv"
    assert imuq("sim", "--profile", "slow", "--duration", "2", "-o", str(imu), "--truth", str(truth)).returncode == 0
    ref = tmp_path / "ref.csv"
    assert imuq("replay", str(imu), "-o", str(ref)).returncode == 0
    fifo = tmp_path / "imu.fifo"
    os.mkfifo(fifo)
    feeder = subprocess.Popen(["sh", "-c", f"cat '{imu}' > '{fifo}'"])
    out = tmp_path / "fifo.csv"
    r = imuq("replay", str(fifo), "-o", str(out), timeout=30)
    feeder.wait(timeout=10)
    assert r.returncode == 0, r.stderr
    assert out.read_bytes() == ref.read_bytes()
    # process substitution: bash's /dev/fd/N; eval reads both of its inputs twice (frame comments, then data)
    r = subprocess.run(["bash", "-c", f"{sys.executable} -m imuq.cli eval <(cat '{ref}') <(cat '{truth}') --json"],
                       capture_output=True, text=True, timeout=60, env=ENV)
    direct = imuq("eval", str(ref), str(truth), "--json")
    assert r.returncode == 0 and r.stdout == direct.stdout.decode(), r.stderr
    # imuq view plays a pipe back too (it tries two headers: the pipe is read once)
    view = subprocess.Popen(["bash", "-c", f"exec {sys.executable} -m imuq.cli view <(cat '{ref}') --http-port 0"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV)
    try:
        line = view.stdout.readline() if view.stdout else ""
        assert ": open http://127.0.0.1:" in line and "playing back /dev/fd/" in line, line
    finally:
        view.kill()
        view.communicate(timeout=10)


def test_sigterm_and_sighup_remove_the_temporary_output(tmp_path: Path) -> None:
    """Row 11: .NAME.XXXX.tmp files of hundreds of MB were left behind (SIGINT was clean)."""
    import signal
    import time
    imu = tmp_path / "imu.csv"
    assert imuq("sim", "--profile", "drone", "--duration", "600", "-o", str(imu), "--truth",
                str(tmp_path / "t.csv"), timeout=300).returncode == 0
    for sig, status in ((signal.SIGTERM, 128 + 15), (signal.SIGHUP, 128 + 1), (signal.SIGINT, 130)):
        out = tmp_path / f"out-{sig.name}.csv"
        # the child starts with the signals at their defaults even where the test runs in the background or
        # under nohup (an ignored signal stays ignored by design: imuq.cli keeps it so)
        proc = subprocess.Popen([sys.executable, "-m", "imuq.cli", "replay", str(imu), "-o", str(out)],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=ENV,
                                preexec_fn=default_signals)
        end = time.monotonic() + 60
        while not list(tmp_path.glob(f".{out.name}.*.tmp")):  # until the temporary output exists
            assert proc.poll() is None and time.monotonic() < end, "replay ended before the signal"
            time.sleep(0.01)
        proc.send_signal(sig)
        proc.communicate(timeout=60)
        assert proc.returncode == status, (sig, proc.returncode)
        assert not out.exists() and list(tmp_path.glob(".*.tmp")) == [], sig


def test_force_keeps_the_mode_of_the_replaced_file(tmp_path: Path) -> None:
    """Row 12: --force on an existing 0600 file gave 0644."""
    imu = tmp_path / "imu.csv"
    assert imuq("sim", "--profile", "static", "--duration", "1", "-o", str(imu), "--truth",
                str(tmp_path / "t.csv")).returncode == 0
    out = tmp_path / "est.csv"
    out.write_text("secret\n")
    os.chmod(out, 0o600)
    assert imuq("replay", str(imu), "-o", str(out), "--force").returncode == 0
    assert (out.stat().st_mode & 0o7777) == 0o600 and out.read_text().startswith("#")
    new = tmp_path / "new.csv"
    old_umask = os.umask(0o022)
    try:
        assert imuq("replay", str(imu), "-o", str(new)).returncode == 0
    finally:
        os.umask(old_umask)
    assert (new.stat().st_mode & 0o7777) == 0o644


def test_append_refuses_a_file_of_another_kind(tmp_path: Path) -> None:
    """Row 12: `log --append` onto an IMU CSV mixed row kinds; the file no longer replayed."""
    from devemu import DeviceEmulator
    imu = tmp_path / "imu.csv"
    assert imuq("sim", "--profile", "static", "--duration", "1", "-o", str(imu), "--truth",
                str(tmp_path / "t.csv")).returncode == 0
    before = imu.read_bytes()
    ned = tmp_path / "ned.csv"
    with DeviceEmulator(rate_hz=200, transport="tcp", close_after=100) as emu:
        r = imuq("log", emu.path, "-o", str(ned), "--frame", "ned", "--timeout", "2")
    assert r.returncode == 3 and ned.exists()
    ned_before = ned.read_bytes()
    with DeviceEmulator(rate_hz=200, transport="tcp", close_after=100) as emu:
        r1 = imuq("log", emu.path, "-o", str(imu), "--append", "--timeout", "2")
        r2 = imuq("log", emu.path, "-o", str(ned), "--append", "--timeout", "2")  # ENU onto an NED log
    assert r1.returncode == 2 and "is not an imuq flight log of this kind" in r1.stderr.decode()
    assert r1.stderr.decode().count("\n") == 1 and imu.read_bytes() == before
    assert r2.returncode == 2 and "holds NED orientations" in r2.stderr.decode() and ned.read_bytes() == ned_before


def test_log_onto_loop_is_the_host_hearing_itself(tmp_path: Path) -> None:
    """Row 13: `log --force loop://`: the host's own QUERY echoed back counted as the first valid frame, and the
    existing file was replaced by an empty log."""
    out = tmp_path / "flight.csv"
    out.write_text("# a log worth keeping\nt,qw,qx,qy,qz,flags,seq\n0.1,1,0,0,0,0,1\n")
    before = out.read_bytes()
    r = imuq("log", "loop://", "-o", str(out), "--force", "--timeout", "2")
    err = r.stderr.decode()
    assert r.returncode == 4 and "sends back the host's own commands" in err and err.count("\n") == 1, err
    assert out.read_bytes() == before


@pytest.mark.parametrize("value,what", [("1e30", "outside the range of times"), ("-1e10", "outside the range"),
                                        ("1_000", "not a number"), ("\u0661\u0662", "not a number"),
                                        ("0x10", "not a number"), ("\uff11", "not a number")])
def test_one_strict_number_rule(tmp_path: Path, value: str, what: str) -> None:
    """Row 14: t = 1e30 gave numpy RuntimeWarnings and a nonsense time; 1_000 and Arabic-Indic digits were read."""
    col = "t" if "range" in what else "gx"
    p = tmp_path / "imu.csv"
    t = value if col == "t" else "0.002"
    g = value if col == "gx" else "0"
    p.write_text(f"t,gx,gy,gz,ax,ay,az\n0.001,0,0,0,0,0,9.8\n{t},{g},0,0,0,0,9.8\n", encoding="utf-8")
    r = imuq("replay", str(p), "-o", str(tmp_path / "o.csv"))
    err = r.stderr.decode()
    assert r.returncode == 2 and what in err and ":3:" in err and err.count("\n") == 1, err
    assert "Warning" not in err and not (tmp_path / "o.csv").exists()
