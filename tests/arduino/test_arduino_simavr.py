"""The Arduino library's ImuqStream sketch (build/arduino/imuq, built by arduino-mk for the Mega 2560) on a
simulated ATmega2560 (tests/avr/simavr_board.c, libsimavr) with the project's simulated MPU-6050 on TWI (the QEMU
boards' chip model and test profile) and UART0 on a pty, driven by the host tools as a user runs them:
`imuq stream` and `imuq log --raw` on the pty, `imuq replay` of the raw log, which must give the board's Q16
quaternions bit for bit, and the attitude scored against the profile's truth. The board runner and every tool are
subprocesses this module starts and ends by their own handles."""
from __future__ import annotations

import json
import os
import subprocess
import sys
import time
import tty
from pathlib import Path
from typing import List, Optional, Tuple

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests" / "e2e"))  # fwcheck: the firmware e2e tests' log and replay checks
import fwcheck  # noqa: E402
from imuq import eval as ev  # noqa: E402
from imuq import fwprofile  # noqa: E402

BOARD_BIN = ROOT / "build" / "avr" / "simavr_board"
ELF = ROOT / "build" / "arduino" / "sketches" / "ImuqStream-mega" / "ImuqStream_.elf"
BAUD = "500000"
RATE_HZ = 50


class SimBoard:
    """simavr_board with --wait: the pty exists before the board is powered; go() powers it."""

    def __init__(self, ints: Path) -> None:
        for p in (BOARD_BIN, ELF):
            if not p.exists():
                pytest.fail(f"{p} is missing: run 'make test-arduino-sim' (it builds it first)")
        self.proc = subprocess.Popen([str(BOARD_BIN), "--mcu", "atmega2560", "--profile", "test", "--ints", str(ints),
                                      "--wait", str(ELF)], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                     stderr=subprocess.PIPE, text=True)
        self.pty = ""
        assert self.proc.stdout is not None
        for line in self.proc.stdout:
            if line.startswith("pty "):
                self.pty = line.split()[1]
                break
        assert self.pty, "simavr_board printed no pty"

    def go(self) -> None:
        assert self.proc.stdin is not None
        self.proc.stdin.write("go\n")
        self.proc.stdin.flush()

    def stop(self) -> str:
        if self.proc.poll() is None:
            self.proc.terminate()
        out, err = self.proc.communicate(timeout=30)
        assert "CRASHED" not in out and self.proc.returncode == 0, (self.proc.returncode, out, err)
        return out + err


def tool(*args: str) -> subprocess.Popen:
    env = dict(os.environ, PYTHONPATH=str(ROOT / "host"), COLUMNS="120")
    return subprocess.Popen([sys.executable, "-m", "imuq.cli", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env)


def wait_open(proc: subprocess.Popen, path: str, timeout: float = 20.0) -> None:
    """Until proc has the pty open (its /proc fds), so that it sees the board's boot."""
    real = os.path.realpath(path)
    t_end = time.monotonic() + timeout
    while time.monotonic() < t_end:
        assert proc.poll() is None, proc.communicate()
        try:
            fds = os.listdir(f"/proc/{proc.pid}/fd")
        except FileNotFoundError:
            fds = []
        for fd in fds:
            try:
                if os.path.realpath(f"/proc/{proc.pid}/fd/{fd}") == real:
                    return
            except OSError:
                pass
        time.sleep(0.05)
    pytest.fail(f"{proc.args} did not open {path}")


def run_tool_on_board(tmp: Path, *args: str, timeout: float = 120.0) -> Tuple[subprocess.CompletedProcess, Path,
                                                                                str]:
    ints = tmp / "ints.txt"
    board = SimBoard(ints)
    p: Optional[subprocess.Popen] = None
    try:
        p = tool(*[a.replace("PTY", board.pty) for a in args])
        wait_open(p, board.pty)
        board.go()
        out, err = p.communicate(timeout=timeout)
        done = subprocess.CompletedProcess(p.args, p.returncode, out, err)
    finally:
        if p is not None and p.poll() is None:
            p.kill()
            p.communicate(timeout=10)
        summary = board.stop()
    return done, ints, summary


def pulses(ints: Path) -> Tuple[np.ndarray, np.ndarray]:
    """(AVR time us, model step ms) of every data-ready pulse the chip model raised."""
    a = np.loadtxt(ints, dtype=np.int64, ndmin=2)
    return a[:, 0], a[:, 1]


def model_ms_of(t_us: np.ndarray, avr_us: np.ndarray, model_ms: np.ndarray) -> np.ndarray:
    """The model step of each device sample: the device's clock starts in hal_init (c0 us after power-up, within the
    first sample period), so sample k is pulse j0 + k with avr_us[j0] - t_us[0] = c0 in [0, one period); the same
    offset (to the ISR's latency and micros()'s 4 us) for every sample: none was missed."""
    j0 = int(np.nonzero(avr_us - t_us[0] >= 0)[0][0])
    assert avr_us[j0] - t_us[0] < 1_000_000 // RATE_HZ
    j = j0 + np.arange(len(t_us))
    assert j[-1] < len(avr_us)
    off = avr_us[j] - t_us
    assert off.max() - off.min() <= 64, (off.min(), off.max())
    return model_ms[j]


def test_stream_jsonl_from_the_simulated_arduino(tmp_path: Path) -> None:
    r, _, summary = run_tool_on_board(tmp_path, "stream", "PTY", "--baud", BAUD, "--jsonl", "--duration", "4")
    assert r.returncode == 0 and "Traceback" not in r.stderr, r.stderr
    recs = [json.loads(ln) for ln in r.stdout.splitlines()]
    assert len(recs) > 50, (r.stderr, summary)
    t = np.array([x["t_us"] for x in recs])
    assert np.all(np.diff(t) > 0)
    # 50 orientation records per second of device time, every one: the sequence numbers have no gaps
    assert abs(np.median(np.diff(t)) - 1_000_000 / RATE_HZ) <= 8
    assert "lost 0 in 0 gaps, CRC errors 0, framing errors 0, device resets 0" in r.stderr, r.stderr
    for x in recs:
        assert abs(x["qw"] ** 2 + x["qx"] ** 2 + x["qy"] ** 2 + x["qz"] ** 2 - 1) < 1e-3
    print(f"\n{r.stderr.strip().splitlines()[-1]}\n{summary.strip().splitlines()[-1]}")


@pytest.fixture(scope="module")
def logged(tmp_path_factory) -> Tuple[Path, Path, str]:
    tmp = tmp_path_factory.mktemp("arduino")
    out = tmp / "flight.csv"
    # 16 s of wall time: simavr runs the board at about 0.6x real time, so ~9 s of device time (the 5.2 s profile
    # after the 1.2 s still start, and part of its repeat)
    r, ints, summary = run_tool_on_board(tmp, "log", "PTY", "--baud", BAUD, "--raw", "-o", str(out),
                                         "--duration", "16")
    assert r.returncode == 0 and "Traceback" not in r.stderr, r.stderr
    print(f"\n{summary.strip().splitlines()[-1]}")
    return out, ints, summary


def test_log_is_the_boot_and_every_sample(logged) -> None:
    out, _, _ = logged
    log, raw = fwcheck.read_log(out), fwcheck.read_log(out.with_name("flight.raw.csv"))
    hello = [c for _, c in raw.comments if c.startswith("hello: ")][0]
    f = fwcheck.hello_fields(hello[len("hello: "):])
    assert f["board"] == "arduino-atmega2560" and f["reason"] == "boot", hello
    assert fwcheck.ranges_of(hello[len("hello: "):]) == (3, 3, RATE_HZ)
    assert not [c for _, c in log.comments + raw.comments if c.startswith("lost ")]
    t = np.array([fwcheck.t_us_of(row[0]) for row in raw.rows], dtype=np.int64)
    assert len(t) > 6 * RATE_HZ
    d = np.diff(t)
    assert np.all(np.abs(d - 1_000_000 // RATE_HZ) <= 64), (d.min(), d.max())
    losses = [c for _, c in raw.comments if c.startswith("device: losses ")]
    assert losses and all("missed_samples=0" in c for c in losses), losses


def test_replay_of_the_raw_log_is_the_board_bit_for_bit(logged, tmp_path: Path) -> None:
    out, _, _ = logged
    est = tmp_path / "est.csv"
    r = tool("replay", str(out.with_name("flight.raw.csv")), "-o", str(est))
    so, se = r.communicate(timeout=60)
    assert r.returncode == 0, se
    assert "bit for bit" in so and "note:" not in se, (so, se)
    rep = fwcheck.read_log(est)
    by_t = {fwcheck.t_us_of(row[0]): tuple(fwcheck.q16_of(v) for v in row[1:5]) for row in rep.rows}
    log = fwcheck.read_log(out)
    recs = [(fwcheck.t_us_of(row[0]), tuple(fwcheck.q16_of(v) for v in row[1:5])) for row in log.rows]
    assert len(recs) > 6 * RATE_HZ
    assert [by_t[t] for t, _ in recs] == [q for _, q in recs]


def test_attitude_against_the_profile_truth(logged) -> None:
    out, ints, _ = logged
    raw = fwcheck.read_log(out.with_name("flight.raw.csv"))
    log = fwcheck.read_log(out)
    raw_t = np.array([fwcheck.t_us_of(row[0]) for row in raw.rows], dtype=np.int64)
    ms = dict(zip(raw_t.tolist(), model_ms_of(raw_t, *pulses(ints)).tolist()))
    t = np.array([fwcheck.t_us_of(row[0]) for row in log.rows], dtype=np.int64)
    q = np.array([[fwcheck.q16_of(v) for v in row[1:5]] for row in log.rows], dtype=np.float64) / 65536.0
    keep = t > 1_600_000  # after the boot calibration and the start-up period, as the QEMU boards' test
    truth = fwprofile.truth(fwprofile.load("test"), np.array([ms[int(v)] * 1000 for v in t[keep]]))
    m = ev.evaluate(q[keep], truth)
    print("\narduino-atmega2560 (simavr) vs truth:", {k: round(v, 3) for k, v in m.items()})
    assert m["inclination_rms_deg"] < 0.5 and m["inclination_max_deg"] < 1.5, m
    assert m["total_rms_deg"] < 1.0, m


UNO_ELF = ROOT / "build" / "arduino" / "sketches" / "ImuqRollPitchYaw-uno" / "ImuqRollPitchYaw_.elf"


def _euler_deg(q) -> Tuple[float, float]:
    w, x, y, z = q
    roll = np.degrees(np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y)))
    pitch = np.degrees(np.arcsin(np.clip(2 * (w * y - z * x), -1, 1)))
    return float(roll), float(pitch)


def test_roll_pitch_yaw_sketch_on_the_simulated_uno() -> None:
    """ImuqRollPitchYaw (the float twin, polled at 100 Hz) on the ATmega328P with the same chip model: its lines
    while the profile is still (the first 1.2 s) give the profile's initial roll and pitch, then it follows the
    motion."""
    if not UNO_ELF.exists():
        pytest.fail(f"{UNO_ELF} is missing: run 'make test-arduino-sim' (it builds it first)")
    p = subprocess.Popen([str(BOARD_BIN), "--mcu", "atmega328p", "--profile", "test", "--seconds", "3",
                          str(UNO_ELF)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert p.stdout is not None
        pty = next(ln.split()[1] for ln in p.stdout if ln.startswith("pty "))
        fd = os.open(pty, os.O_RDONLY | os.O_NOCTTY)
        tty.setraw(fd)  # no echo back into the board's receiver
        buf = b""
        try:
            while True:
                try:
                    chunk = os.read(fd, 4096)
                except OSError:  # the board ended: the pty is gone
                    break
                if not chunk:
                    break
                buf += chunk
        finally:
            os.close(fd)
        out, err = p.communicate(timeout=60)
    finally:
        if p.poll() is None:
            p.kill()
            p.communicate(timeout=10)
    assert p.returncode == 0, (out, err)
    lines = buf.decode("ascii", "replace").replace("\r", "").splitlines()
    assert "roll,pitch,yaw" in lines and not any(ln.startswith("# ") for ln in lines), lines[:5]
    rows = [tuple(float(v) for v in ln.split(",")) for ln in lines[lines.index("roll,pitch,yaw") + 1:]
            if ln.count(",") == 2]
    assert len(rows) >= 25, lines  # ten a second over ~2.9 s
    roll0, pitch0 = _euler_deg(fwprofile.load("test").q0)
    still = rows[3:10]  # 0.4 .. 1.0 s: settled, before the first move at 1.2 s
    for r, pt, _ in still:
        assert abs(r - roll0) < 1.0 and abs(pt - pitch0) < 1.0, (still, roll0, pitch0)
    assert max(abs(r - roll0) for r, _, _ in rows[14:]) > 10.0, rows  # the 90 deg/s roll from 1.2 s on
    print(f"\nImuqRollPitchYaw on the simulated Uno: {len(rows)} lines, still at {still[-1]} "
          f"(profile: {roll0:.1f}, {pitch0:.1f}); {out.strip().splitlines()[-1]}")
