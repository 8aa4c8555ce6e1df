"""Runs a firmware image under QEMU with its UART on a local TCP port and collects the decoded frames.

Deterministic: -icount shift=0,align=off,sleep=off. Robust: a free port picked by the OS, bounded waits everywhere,
and only the QEMU process this module started is ever killed (by its PID, through Popen)."""
from __future__ import annotations

import socket
import subprocess
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, List, Optional

from imuq import protocol as P

MACHINES = {"qemu-m3": "mps2-an385", "qemu-m0": "microbit"}


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@dataclass
class Session:
    proc: subprocess.Popen
    sock: socket.socket
    decoder: P.FrameDecoder = field(default_factory=P.FrameDecoder)
    frames: List[P.Frame] = field(default_factory=list)
    tx_seq: int = 0

    def read_until(self, done: Callable[[List[P.Frame]], bool], timeout_s: float) -> bool:
        """Reads frames until done(frames) or the timeout; False on timeout or when the link closes."""
        end = time.monotonic() + timeout_s
        while not done(self.frames):
            left = end - time.monotonic()
            if left <= 0:
                return False
            self.sock.settimeout(min(left, 0.5))
            try:
                data = self.sock.recv(1 << 16)
            except socket.timeout:
                continue
            if not data:
                return False
            self.frames += self.decoder.feed(data)
        return True

    def send(self, ftype: int, payload: bytes = b"") -> int:
        seq = self.tx_seq
        self.sock.sendall(P.encode_frame(ftype, seq, payload))
        self.tx_seq += 1
        return seq

    def close(self) -> None:
        try:
            self.sock.close()
        finally:
            if self.proc.poll() is None:
                self.proc.kill()
            self.proc.wait(timeout=10)


def launch(elf: Path, board: str, port: int) -> subprocess.Popen:
    """Starts QEMU with elf on the board's machine, its UART a TCP server on port; the guest runs once a client
    connects (wait=on). The caller owns the process (kill it by this Popen)."""
    return subprocess.Popen(
        ["qemu-system-arm", "-M", MACHINES[board], "-display", "none", "-monitor", "none",
         "-semihosting-config", "enable=on,target=native", "-icount", "shift=0,align=off,sleep=off",
         "-serial", f"tcp:127.0.0.1:{port},server=on,wait=on,nodelay=on", "-kernel", str(elf)],
        stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)


def connect(proc: subprocess.Popen, port: int, timeout_s: float = 10.0) -> Optional[socket.socket]:
    """Connects to the UART of a QEMU started by launch(); None if it does not come up in time or exits."""
    end = time.monotonic() + timeout_s
    while time.monotonic() < end and proc.poll() is None:
        try:
            return socket.create_connection(("127.0.0.1", port), timeout=1.0)
        except OSError:
            time.sleep(0.05)
    return None


def stop(proc: subprocess.Popen) -> str:
    """Kills a QEMU started by launch() (this process only, by its PID) and returns its stderr."""
    if proc.poll() is None:
        proc.kill()
    _out, err = proc.communicate(timeout=10)
    return err.decode(errors="replace") if err else ""


def start(elf: Path, board: str, connect_timeout_s: float = 10.0) -> Session:
    """Boots elf on the board's QEMU machine and connects to its UART (QEMU waits for us: wait=on)."""
    last_err: Optional[str] = None
    for _attempt in range(3):
        port = free_port()
        proc = launch(elf, board, port)
        sock = connect(proc, port, connect_timeout_s)
        if sock is not None:
            return Session(proc, sock)
        last_err = stop(proc)
    raise RuntimeError(f"QEMU did not come up for {elf}: {last_err}")


def messages(frames: List[P.Frame]) -> List[P.Message]:
    return [P.parse_frame(f) for f in frames]
