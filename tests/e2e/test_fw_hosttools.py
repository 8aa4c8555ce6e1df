"""The host tools (`imuq log`, `stream`, `plot`, `send`, `ports`) against the QEMU firmware (qemu-m3, fixed test
profile), run as the user runs them: subprocesses on a `socket://` URL. Between them and QEMU's UART sits the cable
(tests/e2e/cable.py), a TCP relay that keeps an exact copy of the device's bytes -- decoded independently with
imuq.protocol to know what the tool received -- and cuts the link inside a frame when told to: killing QEMU (by
its own Popen) with half a frame in flight, unplugging and plugging back in, or moving to a freshly booted QEMU.
Every process a test starts is ended by the test (by its Popen), nothing else is touched."""
from __future__ import annotations

import json
import math
import os
import pty
import re
import struct
import subprocess
import sys
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Dict, List, Optional, Tuple

import numpy as np
import pytest

import fwcheck
import fwqemu
from cable import Cable
from conftest import ROOT, image
from imuq import fwprofile
from imuq.csvio import write_quat_csv
from imuq.eval import evaluate
from imuq import protocol as P
from imuq.plot import plot_flight, read_csv, save_plot

BOARD = "qemu-m3"
ORI, RAW = P.FrameType.ORIENTATION, P.FrameType.RAW


class Bench:
    """The QEMU processes, cables and tool processes of one test; close() ends each of them by its own handle."""

    def __init__(self) -> None:
        self.qemus: List[subprocess.Popen] = []
        self.cables: List[Cable] = []
        self.tools: List[subprocess.Popen] = []

    def qemu(self, name: str = "imuq-test") -> Tuple[subprocess.Popen, int]:
        port = fwqemu.free_port()
        proc = fwqemu.launch(image(BOARD, name), BOARD, port)
        self.qemus.append(proc)
        return proc, port

    def cable(self, upstream_port: int, settle_s: float = 0.25) -> Cable:
        c = Cable(upstream_port, settle_s=settle_s)
        self.cables.append(c)
        return c

    def tool(self, *args: str, env: Optional[Dict[str, str]] = None, **kw) -> subprocess.Popen:
        env = dict(os.environ, PYTHONPATH=str(ROOT / "host"), COLUMNS="120", **(env or {}))
        kw.setdefault("stdout", subprocess.PIPE)
        p = subprocess.Popen([sys.executable, "-m", "imuq.cli", *args], stderr=subprocess.PIPE, text=True, env=env,
                             **kw)
        self.tools.append(p)
        return p

    def run(self, *args: str, timeout: float = 30.0) -> subprocess.CompletedProcess:
        p = self.tool(*args)
        out, err = p.communicate(timeout=timeout)
        return subprocess.CompletedProcess(p.args, p.returncode, out, err)

    def close(self) -> None:
        for p in self.tools:
            if p.poll() is None:
                p.kill()
                p.communicate(timeout=10)
        for c in self.cables:
            c.close()
        for q in self.qemus:
            fwqemu.stop(q)


@pytest.fixture
def bench():
    b = Bench()
    try:
        yield b
    finally:
        b.close()


@pytest.fixture(scope="module")
def module_bench():
    b = Bench()
    try:
        yield b
    finally:
        b.close()


def orientations(msgs: List[P.Message]) -> List[P.Orientation]:
    return [m for m in msgs if isinstance(m, P.Orientation)]


def raw_samples(msgs: List[P.Message]) -> List[P.RawSample]:
    return [m for m in msgs if isinstance(m, P.RawSample)]


def log_records(log: fwcheck.LogFile) -> List[Tuple[int, int, int, int, int, int, int]]:
    """(t_us, w, x, y, z, flags, seq) of every row of an orientation log, exactly as the device sent it."""
    return [(fwcheck.t_us_of(r[0]), *(fwcheck.q16_of(v) for v in r[1:5]), int(r[5]), int(r[6])) for r in log.rows]


def wire_records(oris: List[P.Orientation]) -> List[Tuple[int, int, int, int, int, int, int]]:
    return [(o.t_us, o.w, o.x, o.y, o.z, o.flags, o.seq) for o in oris]


def raw_log_samples(log: fwcheck.LogFile) -> List[Tuple[int, ...]]:
    """(t_us, ax, ay, az, gx, gy, gz) counts of every row of a raw log."""
    i = log.header.split(",").index("t_us")
    return [tuple(int(v) for v in r[i:i + 7]) for r in log.rows]


def wire_samples(raws: List[P.RawSample]) -> List[Tuple[int, ...]]:
    return [(r.t_us, r.ax, r.ay, r.az, r.gx, r.gy, r.gz) for r in raws]


def replay_segment(ori_log: fwcheck.LogFile, raw_log: fwcheck.LogFile, hello: str, rows: slice,
                   raw_rows: slice) -> Tuple[int, List[int]]:
    """Replays the raw samples of one boot of the device (rows of the raw log) with the calibration windows the
    log's '# device:' lines give, and compares the orientation rows: (records compared, mismatching indices)."""
    gyro, accel, rate = fwcheck.ranges_of(hello)
    samples = raw_log_samples(raw_log)[raw_rows]
    lo, hi = raw_rows.start or 0, raw_rows.stop if raw_rows.stop is not None else len(raw_log.rows)
    texts = [c[len("device: "):] for n, c in raw_log.comments if c.startswith("device: ") and lo <= n <= hi]
    rep = fwcheck.replay([s[0] for s in samples], np.array([s[1:] for s in samples]), gyro, accel, rate, texts)
    assert rep.results == rep.fw_results and rep.windows, (rep.windows, rep.fw_results)
    recs = log_records(ori_log)[rows]
    bad = fwcheck.mismatches(rep, [r[0] for r in recs], np.array([r[1:5] for r in recs]), [r[5] for r in recs])
    return len(recs), bad


# ---- imuq log: QEMU killed with a frame in flight ----------------------------------------------------------
@dataclass
class KilledRun:
    rc: int
    err: str
    out: Path
    cable: Cable
    qemu: subprocess.Popen
    seconds: float


N_KILL = 800


@pytest.fixture(scope="module")
def killed_run(module_bench: Bench, tmp_path_factory) -> KilledRun:
    q, port = module_bench.qemu()
    cable = module_bench.cable(port)
    # the 800th orientation frame (8 s of device time): half of it goes out, then QEMU dies
    cut = cable.cut_in(ORI, N_KILL, action=lambda: fwqemu.stop(q))
    out = tmp_path_factory.mktemp("killed") / "flight.csv"
    t0 = time.monotonic()
    r = module_bench.run("log", cable.url, "-o", str(out), "--raw", "--timeout", "5", timeout=60)
    seconds = time.monotonic() - t0
    assert cut.is_set(), f"the cable was never cut: {cable.error} {r.stderr}"
    return KilledRun(r.returncode, r.stderr, out, cable, q, seconds)


def test_log_says_the_link_died_and_keeps_every_complete_record(killed_run: KilledRun) -> None:
    run, cable = killed_run, killed_run.cable
    assert run.qemu.returncode == -9, "QEMU was killed by the test"
    assert run.rc == 3, run.err
    assert "Traceback" not in run.err
    assert re.search(r"error: link to socket://127\.0\.0\.1:\d+ lost: device disconnected", run.err), run.err

    # what reached the tool: one connection, a prefix of the device's stream, ending inside the cut frame
    assert len(cable.deliveries) == 1 and cable.error is None
    got = bytes(cable.deliveries[0])
    cut = cable.last_cut()
    assert bytes(cable.device).startswith(got)
    assert cut.frame.type == ORI and 0 < cut.kept < cut.wire_len and got[-1] != 0
    assert got[-cut.kept - 1] == 0  # the cut frame's first bytes follow the last delimiter
    msgs, stats = fwcheck.decode(got)
    assert stats.errors == 0
    lost = P.parse_frame(cut.frame)

    log = fwcheck.read_log(run.out)  # ends with a newline, every row complete
    raw = fwcheck.read_log(run.out.with_name("flight.raw.csv"))
    oris, raws = orientations(msgs), raw_samples(msgs)
    assert log_records(log) == wire_records(oris)  # every complete record, exactly, in order
    assert raw_log_samples(raw) == wire_samples(raws)
    assert f"holds the {len(log.rows)} complete records received" in run.err
    # only the record whose frame was cut is missing: the next one, 10 ms after the last one logged
    assert isinstance(lost, P.Orientation) and lost.t_us == oris[-1].t_us + 10_000 and len(oris) == N_KILL - 1

    hello = msgs[0]
    assert isinstance(hello, P.Hello) and hello.reason == P.HELLO_BOOT and hello.board == BOARD
    for f in (log, raw):
        assert f.comments[0][1] == f"imuq flight log, protocol {P.PROTOCOL_VERSION}, source {cable.url}"
        assert f.comments[1][1] == f"hello: {hello.describe()}"
    texts = [m.text for m in msgs if isinstance(m, P.Text)]
    assert texts and [c for _, c in raw.comments if c.startswith("device: ") and not
                      c.startswith("device: losses ")] == [f"device: {t}" for t in texts]
    # the device's loss counters: a line for its first STATUS (then only when a counter changes: none does here)
    status = [m for m in msgs if isinstance(m, P.Status)]
    losses = [c for _, c in raw.comments if c.startswith("device: losses ")]
    assert losses == [f"device: losses {status[0].losses_kv()}"]

    # the log alone replays bit for bit: its raw counts, its hello's ranges, its calibration lines
    n, bad = replay_segment(log, raw, hello.describe(), slice(None), slice(None))
    assert n == N_KILL - 1 and bad == []
    print(f"\nkilled mid-frame: {len(log.rows)} orientation records and {len(raw.rows)} raw samples logged in "
          f"{run.seconds:.1f} s; cut after {cut.kept} of {cut.wire_len} bytes of ORIENTATION seq {cut.frame.seq} "
          f"(t={lost.t_us} us): that record alone is lost")


def test_imuq_replay_of_the_raw_log_is_the_device(killed_run: KilledRun, bench: Bench, tmp_path: Path) -> None:
    """`imuq replay flight.raw.csv` (the command a user runs) gives the device's own Q16 quaternions, bit for bit,
    at every logged orientation: raw counts, the hello's ranges, the boot and the '# device: cal' windows."""
    est = tmp_path / "est.csv"
    r = bench.run("replay", str(killed_run.out.with_name("flight.raw.csv")), "-o", str(est))
    assert r.returncode == 0, r.stderr
    assert "bit for bit" in r.stdout and "note:" not in r.stderr, (r.stdout, r.stderr)
    rep = fwcheck.read_log(est)
    by_t = {fwcheck.t_us_of(row[0]): tuple(fwcheck.q16_of(v) for v in row[1:5]) for row in rep.rows}
    recs = log_records(fwcheck.read_log(killed_run.out))
    assert len(rep.rows) == len(fwcheck.read_log(killed_run.out.with_name("flight.raw.csv")).rows)
    assert len(recs) == N_KILL - 1
    assert [by_t[t] for t, *_ in recs] == [tuple(q) for _, *q, _f, _s in recs]


def _png_size(path: Path) -> Tuple[int, int]:
    head = path.read_bytes()[:24]
    assert head[:8] == b"\x89PNG\r\n\x1a\n" and head[12:16] == b"IHDR"
    return struct.unpack(">II", head[16:24])


def _truth_csv(log_path: Path, out: Path) -> np.ndarray:
    """The test profile's truth at the log's timestamps, written as t,qw,qx,qy,qz."""
    t_us = np.array([fwcheck.t_us_of(r[0]) for r in fwcheck.read_log(log_path).rows], dtype=np.int64)
    truth = fwprofile.truth(fwprofile.load("test"), t_us)
    write_quat_csv(out, t_us / 1e6, truth)
    return truth


def test_plot_of_the_firmware_log(killed_run: KilledRun, bench: Bench, tmp_path: Path) -> None:
    truth = tmp_path / "truth.csv"
    truth_q = _truth_csv(killed_run.out, truth)
    png = tmp_path / "flight.png"
    r = bench.run("plot", str(killed_run.out), "-o", str(png), "--truth", str(truth))
    assert r.returncode == 0 and "Traceback" not in r.stderr, r.stderr
    assert _png_size(png) == (1100, 1100)
    fig = plot_flight(read_csv(killed_run.out), read_csv(truth))
    titles = [ax.get_title() for ax in fig.axes]
    assert [tt.split(" (")[0].split(":")[0] for tt in titles[:3]] == \
        ["roll / pitch / yaw", "quaternion components", "output rate"]
    m = re.match(r"error vs truth: inclination RMS ([\d.]+) deg, heading-aligned total RMS ([\d.]+) deg "
                 r"\(offset [-\d.]+ deg\), unaligned total RMS ([\d.]+) deg", titles[3])
    assert m, titles
    # the panel's numbers, computed here from the log and the truth: the angle of q_truth^-1 * q_log
    log = fwcheck.read_log(killed_run.out)
    q = np.array([[fwcheck.q16_of(v) for v in r[1:5]] for r in log.rows]) / 65536.0
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    err = np.degrees(2 * np.arccos(np.clip(np.abs(np.sum(q * truth_q, axis=1)), 0, 1)))
    every = evaluate(q, truth_q)
    assert m.groups() == (f"{every['inclination_rms_deg']:.3f}", f"{every['total_rms_deg']:.3f}",
                          f"{np.sqrt(np.mean(err ** 2)):.3f}")
    # unaligned, so it is mostly the heading the filter cannot know (no magnetometer); aligned it is small
    metrics = evaluate(q[100:], truth_q[100:])
    assert metrics["total_rms_deg"] < 1.0 and metrics["inclination_max_deg"] < 1.5, metrics
    # device time 0.01 .. 7.99 s at 100 Hz: seven full 1 s bins of 100 records, nothing lost
    rate_ax, drops_ax = fig.axes[2], fig.axes[4]
    steps = rate_ax.patches[0].get_data()[0]
    assert list(steps[:7]) == [100.0] * 7, steps
    assert len(drops_ax.patches) == 0 and "frames lost: none" in titles[2]


# ---- imuq log --reconnect: unplugged and plugged back in, then the device restarted ------------------------
@dataclass
class ReconnectRun:
    rc: int
    err: str
    out: Path
    cable: Cable
    seconds: float
    outage_s: float


RECONNECT_DURATION_S = 5.0
OUTAGE_S = 1.2  # longer than the tool's --timeout: the time the link is down is no idle time


@pytest.fixture(scope="module")
def reconnect_run(module_bench: Bench, tmp_path_factory) -> ReconnectRun:
    q1, port1 = module_bench.qemu()
    cable = module_bench.cable(port1)
    out = tmp_path_factory.mktemp("reconnect") / "flight.csv"
    unplug = cable.cut_in(RAW, 1200)  # 1.2 s of device time (the boot calibration is over), inside a RAW frame
    t0 = time.monotonic()
    p = module_bench.tool("log", cable.url, "-o", str(out), "--raw", "--reconnect", "--timeout", "1",
                          "--duration", str(RECONNECT_DURATION_S))
    assert unplug.wait(20), cable.error
    time.sleep(OUTAGE_S)
    cable.replug()  # the same, still running device; the stream resumes in the middle of a frame
    deadline = time.monotonic() + 10
    while len(cable.deliveries) < 2 and time.monotonic() < deadline:
        time.sleep(0.01)
    assert len(cable.deliveries) == 2, "the tool did not reconnect"
    killed = cable.cut_in(ORI, 100, action=lambda: fwqemu.stop(q1))  # 1 s later QEMU dies mid-frame
    assert killed.wait(20), cable.error
    _q2, port2 = module_bench.qemu()  # a new board boots on the cable
    cable.replug(upstream_port=port2, resume_mid_frame=False)
    out_, err = p.communicate(timeout=60)
    return ReconnectRun(p.returncode, err, out, cable, time.monotonic() - t0, OUTAGE_S)


def test_log_reconnect_continues_and_records_the_losses(reconnect_run: ReconnectRun) -> None:
    run, cable = reconnect_run, reconnect_run.cable
    assert run.rc == 0, run.err
    assert "Traceback" not in run.err and cable.error is None
    assert RECONNECT_DURATION_S <= run.seconds < RECONNECT_DURATION_S + 5
    assert len(re.findall(r"lost: device disconnected [^\n]*; reconnecting", run.err)) == 2, run.err
    assert len(re.findall(r"link back after \d+\.\d s", run.err)) == 2, run.err
    assert "device reset noticed: board=qemu-m3" in run.err
    assert "device resets 1, reconnections 2" in run.err

    # the three connections, each decoded on its own (the tool starts afresh after a reconnection)
    assert len(cable.deliveries) == 3 and len(cable.cuts) == 2
    conns = [fwcheck.decode(bytes(d)) for d in cable.deliveries]
    assert conns[0][1].errors == 0 and conns[2][1].errors == 0
    assert conns[1][1].errors == 1  # plugged in mid-frame: the first fragment is no frame
    oris = [orientations(m) for m, _ in conns]
    raws = [raw_samples(m) for m, _ in conns]
    log = fwcheck.read_log(run.out)
    raw = fwcheck.read_log(run.out.with_name("flight.raw.csv"))
    # everything of the two cut connections; of the last one, what the tool had read when --duration ended
    # (the rest was still in the socket buffers: QEMU runs faster than real time)
    n_last = len(log.rows) - len(oris[0]) - len(oris[1])
    assert log_records(log) == wire_records(oris[0] + oris[1] + oris[2][:n_last]) and n_last > 100
    r_last = len(raw.rows) - len(raws[0]) - len(raws[1])
    assert raw_log_samples(raw) == wire_samples(raws[0] + raws[1] + raws[2][:r_last]) and r_last > 1000

    # 1: unplugged inside a RAW frame, same device back: the frames it sent meanwhile are one exact gap
    seq0 = [m.seq for m in conns[0][0]]
    seq1 = [m.seq for m in conns[1][0]]
    expected, got = (seq0[-1] + 1) & 0xFFFF, seq1[0]
    assert cable.cuts[0].frame.seq == expected and cable.cuts[0].frame.type == RAW
    dev, _ = fwcheck.decode(bytes(cable.device))
    dev_seq = [m.seq for m in dev]
    i, j = dev_seq.index(seq0[-1]), dev_seq.index(got)
    undelivered = j - i - 1  # device frames between the last one delivered whole and the first one after
    assert undelivered > 100 and (got - expected) & 0xFFFF == undelivered
    n0 = len(oris[0])
    comments_at = [c for n, c in log.comments if n == n0]
    assert comments_at[0].startswith(f"link to {cable.url} lost: device disconnected")
    assert re.fullmatch(r"link back after \d+\.\d s \(reconnection 1\)", comments_at[1]), comments_at
    assert comments_at[2] == f"lost {undelivered} frames (expected seq {expected}, got {got})"
    # the time column runs on across the gap (same boot)
    assert oris[1][0].t_us > oris[0][-1].t_us

    # 2: QEMU killed mid-frame, a new one boots: its hello is logged as a device reset, time starts again
    n1 = n0 + len(oris[1])
    comments_at = [c for n, c in log.comments if n == n1]
    hello2 = conns[2][0][0]
    assert isinstance(hello2, P.Hello) and hello2.seq == 0 and hello2.reason == P.HELLO_BOOT
    assert comments_at[0].startswith(f"link to {cable.url} lost: device disconnected")
    assert re.fullmatch(r"link back after \d+\.\d s \(reconnection 2\)", comments_at[1]), comments_at
    assert comments_at[2] == f"device reset: hello: {hello2.describe()}"
    assert not any(c.startswith("lost ") for c in comments_at)
    assert fwcheck.t_us_of(log.rows[n1][0]) == oris[2][0].t_us < 200_000  # 100 ms sensor start-up + 10 ms

    # each boot's complete stretch replays bit for bit from the log alone
    r0, r1 = len(raws[0]), len(raws[0]) + len(raws[1])
    first = replay_segment(log, raw, conns[0][0][0].describe(), slice(0, n0), slice(0, r0))
    last = replay_segment(log, raw, hello2.describe(), slice(n1, None), slice(r1, None))
    assert first[1] == [] and last[1] == [] and first[0] > 50 and last[0] > 100
    print(f"\nreconnect: {len(log.rows)} records ({n0} + {len(oris[1])} + {n_last}) in {run.seconds:.1f} s; "
          f"unplugged {run.outage_s:g} s: {undelivered} device frames lost, counted exactly; QEMU restart: "
          f"reset logged; replayed bit-exact {first[0]} + {last[0]} records")


def test_plot_counts_the_drops_of_the_reconnect_log(reconnect_run: ReconnectRun, tmp_path: Path) -> None:
    png = tmp_path / "r.png"
    fig = save_plot(reconnect_run.out, png)  # what `imuq plot` runs (the CLI itself: test above)
    assert _png_size(png) == (1100, 840)
    log = fwcheck.read_log(reconnect_run.out)
    lost = sum(int(c.split()[1]) for _, c in log.comments if c.startswith("lost "))
    assert lost > 100 and f"frames lost: {lost} in all" in fig.axes[2].get_title()
    values = fig.axes[3].patches[0].get_data()[0]  # frames lost per s, drawn where they were lost
    assert np.nanmax(values) > 0 and np.nanmin(values) == 0
    # the device reset restarts the device's clock; the plot runs on, and marks the reset on every panel
    t_plot = fig.axes[0].lines[0].get_xdata()
    t_plot = t_plot[np.isfinite(t_plot)]  # (the roll line breaks where roll wraps)
    t_log = np.array([fwcheck.t_us_of(r[0]) for r in log.rows]) / 1e6
    assert np.any(np.diff(t_log) < 0) and np.all(np.diff(t_plot) > 0)
    marks = [ln for ln in fig.axes[0].lines if ln.get_linestyle() == "--"]
    assert len(marks) == 1
    i = next(n for n, c in log.comments if c.startswith("device reset"))
    assert t_plot[i - 1] < marks[0].get_xdata()[0] == t_plot[i]


# ---- imuq stream ---------------------------------------------------------------------------------------------
def _euler_deg(w: float, x: float, y: float, z: float) -> Tuple[float, float, float]:
    """Z-Y-X roll, pitch, yaw of the body->earth rotation, from its matrix (independent of imuq's code)."""
    n = math.sqrt(w * w + x * x + y * y + z * z)
    w, x, y, z = w / n, x / n, y / n, z / n
    r20 = 2 * (x * z - w * y)
    r21 = 2 * (y * z + w * x)
    r22 = 1 - 2 * (x * x + y * y)
    r10 = 2 * (x * y + w * z)
    r00 = 1 - 2 * (y * y + z * z)
    return (math.degrees(math.atan2(r21, r22)), math.degrees(math.asin(max(-1.0, min(1.0, -r20)))),
            math.degrees(math.atan2(r10, r00)))


def _check_jsonl(recs: List[Dict], oris: List[P.Orientation]) -> None:
    for rec, o in zip(recs, oris):
        assert (rec["t_us"], rec["seq"], rec["flags"]) == (o.t_us, o.seq, o.flags)
        assert rec["t"] == o.t_us / 1e6
        assert (rec["qw"], rec["qx"], rec["qy"], rec["qz"]) == o.quat  # exact: Q16 / 65536
        want = _euler_deg(*o.quat)
        got = (rec["roll"], rec["pitch"], rec["yaw"])
        assert all(abs(a - b) < 1e-6 for a, b in zip(got, want)) or abs(abs(want[1]) - 90) < 0.1, (got, want)


def test_stream_jsonl_consumer(bench: Bench) -> None:
    q, port = bench.qemu()
    cable = bench.cable(port)
    r = bench.run("stream", cable.url, "--jsonl", "--duration", "1.5")
    assert r.returncode == 0 and "Traceback" not in r.stderr, r.stderr
    recs = [json.loads(ln) for ln in r.stdout.splitlines()]  # every line is one JSON object
    msgs, stats = fwcheck.decode(bytes(cable.deliveries[0]))
    oris = orientations(msgs)
    assert stats.errors == 0 and len(recs) > 100
    assert wire_records(oris[:len(recs)]) == [(x["t_us"], round(x["qw"] * 65536), round(x["qx"] * 65536),
                                               round(x["qy"] * 65536), round(x["qz"] * 65536), x["flags"],
                                               x["seq"]) for x in recs]
    _check_jsonl(recs, oris)
    assert np.all(np.diff([x["t_us"] for x in recs]) == 10_000)  # 100 Hz, nothing missing
    assert "lost 0 in 0 gaps, CRC errors 0, framing errors 0" in r.stderr


def test_stream_jsonl_reconnect(bench: Bench) -> None:
    q, port = bench.qemu()
    cable = bench.cable(port)
    unplug = cable.cut_in(ORI, 200)  # inside an orientation frame
    p = bench.tool("stream", cable.url, "--jsonl", "--reconnect", "--duration", "4", "--timeout", "2")
    assert unplug.wait(20), cable.error
    time.sleep(0.3)
    cable.replug()
    out, err = p.communicate(timeout=30)
    assert p.returncode == 0 and "Traceback" not in err, err
    assert len(cable.deliveries) == 2
    recs = [json.loads(ln) for ln in out.splitlines()]
    c0, c1 = (fwcheck.decode(bytes(d))[0] for d in cable.deliveries)
    oris = orientations(c0) + orientations(c1)
    assert len(orientations(c0)) == 199 and len(recs) > 199 + 20  # and some after the reconnection
    _check_jsonl(recs, oris)
    assert [x["seq"] for x in recs] == [o.seq for o in oris[:len(recs)]]
    assert cable.last_cut().frame.seq not in {x["seq"] for x in recs}
    expected, got = (c0[-1].seq + 1) & 0xFFFF, c1[0].seq
    assert re.search(r"lost: device disconnected [^\n]*; reconnecting\n", err), err
    assert "link back after" in err and "reconnections 1" in err
    assert f"imuq stream: {(got - expected) & 0xFFFF} frames lost before seq {got}\n" in err, err


def test_live_view_on_a_terminal(bench: Bench) -> None:
    q, port = bench.qemu()
    cable = bench.cable(port)
    master, slave = pty.openpty()
    os.set_blocking(master, True)
    chunks: List[bytes] = []

    def drain() -> None:
        while True:
            try:
                data = os.read(master, 65536)
            except OSError:  # EIO once the tool has exited and the slave is closed
                return
            if not data:
                return
            chunks.append(data)

    reader = threading.Thread(target=drain, daemon=True)
    reader.start()
    try:
        p = bench.tool("stream", cable.url, "--duration", "1.5", stdout=slave, stdin=subprocess.DEVNULL,
                       env={"TERM": "xterm-256color", "LINES": "40"})
        os.close(slave)
        slave = -1
        _, err = p.communicate(timeout=30)
        reader.join(timeout=5)
    finally:
        if slave >= 0:
            os.close(slave)
        os.close(master)
    screen = b"".join(chunks).decode(errors="replace")
    assert p.returncode == 0 and "Traceback" not in err and "Traceback" not in screen, err + screen[-2000:]
    assert "\x1b[" in screen  # a terminal: rich redraws in place
    msgs, stats = fwcheck.decode(bytes(cable.deliveries[0]))
    hello = msgs[0]
    assert f"board={BOARD}" in screen and hello.describe()[:40] in screen
    assert "sensor ok" in screen and "roll" in screen and "yaw" in screen
    frames = [int(x) for x in re.findall(r"frames\s+(\d+)", screen)]
    assert frames and 100 < frames[-1] <= len(msgs)
    rates = [float(x) for x in re.findall(r"rate\s+([\d.]+) Hz", screen)]
    assert rates and max(rates) > 0  # records per second of host time (QEMU's time runs faster)
    assert "lost 0 in 0 gaps" in err


# ---- imuq send: every device command, and what the firmware does about it ----------------------------------
def test_send_every_command(bench: Bench) -> None:
    q, port = bench.qemu()
    cable = bench.cable(port, settle_s=0.0)  # what matters is answers, after the command: no need to settle
    marks: Dict[str, int] = {}

    def send(*args: str, rc: int = 0) -> subprocess.CompletedProcess:
        r = bench.run("send", cable.url, *args)
        assert r.returncode == rc and "Traceback" not in r.stderr, (args, r.stdout, r.stderr)
        marks[" ".join(args)] = len(cable.device)  # the device's bytes up to here include its answer
        return r

    r = send("query")
    assert re.search(rf"^hello: board={BOARD} fw=\d+\.\d+\.\d+ .* output=100Hz", r.stdout, re.M), r.stdout
    assert "status: sensor ok, i2c errors 0, device drops 0" in r.stdout
    # the device's losses (protocol 2): none, and the QUERY itself is the one command it received
    assert re.search(r"^losses: tx dropped 0, rx overruns 0, bad commands 0, oversize commands 0, commands dropped "
                     r"0 of 1, missed samples 0$", r.stdout, re.M), r.stdout
    assert "ok: SET_RATE 50" in send("rate", "50").stdout
    assert "device refused SET_RATE: bad argument" in send("rate", "5000", rc=2).stderr
    send("frames", "orientation,status,text")
    send("stop")
    time.sleep(0.3)  # about a second of device time with nothing streamed
    send("start")
    send("calibrate", "200")
    send("calibrate")  # the device default
    send("text", "on")
    assert "ok: SET_TEXT_MODE off" in send("text", "off").stdout
    r = send("reset")
    assert re.search(rf"device rebooted: board={BOARD} .* output=100Hz", r.stdout), r.stdout

    # what the firmware did, from its own byte stream (binary frames, and the text-mode lines in between)
    dev = bytes(cable.device)

    def frame_end(pos: int) -> int:
        # a mark is taken whenever the tool returns, often in the middle of a frame the device is sending: the
        # segment boundary moves to that frame's end (its 0x00 delimiter), so the frame is in one segment, never
        # cut in two and lost to both
        if pos == 0 or dev[pos - 1] == 0:
            return pos
        i = dev.find(b"\x00", pos)
        return len(dev) if i < 0 else i + 1

    def frames_between(a: str, b: Optional[str]) -> List[P.Message]:
        return fwcheck.decode(dev[frame_end(marks[a]):frame_end(marks[b]) if b else len(dev)])[0]

    def acks(msgs: List[P.Message], ftype: int) -> List[P.Ack]:
        return [m for m in msgs if isinstance(m, P.Ack) and m.cmd_type == ftype]

    # rate 50: the orientation frames after its ACK are 20 samples (20 ms) apart
    m = frames_between("query", "rate 50")
    ack = acks(m, P.FrameType.SET_RATE)[0]
    after = [x.t_us for x in m[m.index(ack) + 1:] if isinstance(x, P.Orientation)]
    after += [x.t_us for x in frames_between("rate 50", "frames orientation,status,text")
              if isinstance(x, P.Orientation)]
    assert len(after) > 10 and set(np.diff(after)) == {20_000}, np.diff(after)
    assert acks(frames_between("rate 50", "rate 5000"), P.FrameType.SET_RATE)[0].result == P.ACK_BAD_ARG
    # frames orientation,status,text: no RAW after its ACK
    m = frames_between("rate 5000", "stop")
    ack = acks(m, P.FrameType.SET_FRAMES)[0]
    assert not any(isinstance(x, P.RawSample) for x in m[m.index(ack) + 1:])
    assert any(isinstance(x, P.Orientation) for x in m[m.index(ack) + 1:])
    # stop ... start: nothing periodic in between, and the stream then resumes with a hole in device time
    m = frames_between("frames orientation,status,text", "start")
    i_stop, i_start = m.index(acks(m, P.FrameType.STOP)[0]), m.index(acks(m, P.FrameType.START)[0])
    last_before = [x.t_us for x in m[:i_stop] if isinstance(x, P.Orientation)][-1]
    assert not any(isinstance(x, (P.Orientation, P.RawSample, P.Status)) for x in m[i_stop + 1:i_start])
    after = m[i_start + 1:] + frames_between("start", "calibrate 200")
    first_after = [x.t_us for x in after if isinstance(x, P.Orientation)][0]
    assert first_after - last_before > 500_000
    # calibrate 200 and calibrate (default = the boot window, 1000 ms): windows of 200 and 1000 samples
    texts = [x.text for x in frames_between("start", "text off") if isinstance(x, P.Text)]
    starts = [re.match(r"cal start (\d+) samples (\d+)", t) for t in texts]
    ends = [re.match(r"cal end (\d+) result", t) for t in texts]
    starts, ends = [s for s in starts if s], [e for e in ends if e]
    assert [int(s.group(2)) for s in starts] == [200, 1000], texts
    assert [int(e.group(1)) - int(s.group(1)) for s, e in zip(starts, ends)] == [199_000, 999_000]
    # text on: text lines, acknowledged in text by 'text off', then binary frames again
    text_part = dev[marks["text on"]:marks["text off"]]
    assert re.search(rb"\r\nQ,\d+,-?\d\.\d{6},-?\d\.\d{6},-?\d\.\d{6},-?\d\.\d{6}\r\n", text_part)
    assert b"# ack 0x88 result 0\r\n" in text_part
    assert any(isinstance(x, P.Orientation) for x in frames_between("text off", "reset"))
    # reset: a boot HELLO (sequence 0), the default rate again, time from zero
    m = frames_between("text off", None)
    boot = [x for x in m if isinstance(x, P.Hello) and x.reason == P.HELLO_BOOT]
    assert len(boot) == 1 and boot[0].seq == 0 and boot[0].output_rate_hz == 100
    t_after = [x.t_us for x in m[m.index(boot[0]):] if isinstance(x, P.Orientation)]
    assert t_after and t_after[0] < 200_000 and set(np.diff(t_after)) <= {10_000}  # 100 ms sensor start-up


def test_ports_runs(bench: Bench) -> None:
    r = bench.run("ports")
    assert r.returncode == 0 and r.stdout.strip() and "Traceback" not in r.stderr
