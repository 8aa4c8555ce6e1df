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
from typing import List, Optional

import pytest

from imuq import protocol as P

ROOT = Path(__file__).resolve().parents[2]
ENV = dict(os.environ, PYTHONPATH=str(ROOT / "host"))


def imuq(*args: str, timeout: float = 60, **kw: object) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "imuq.cli", *args], capture_output=True, timeout=timeout, env=ENV,
                          **kw)  # type: ignore[call-overload]


class ScriptedDevice:
    """A TCP 'device' that sends the given bytes to the first host that connects, then closes the link."""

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
