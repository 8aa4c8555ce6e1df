"""9-axis on the QEMU boards (issue 20): the firmware reads the simulated QMC5883L beside the MPU-6050 (the imuq-mag
images: the test profile, and a magnet on the board from model ms 16000 to 20000, mk/firmware.mk), says so in
HELLO, sends the magnetometer in RAW and STATUS, takes a calibration by command; its 9-axis quaternions are scored
against the profile's truth (heading included), the magnet is flagged and the heading held and recovered; `imuq
log` + `imuq replay` of its raw log give its quaternions bit for bit. The images without the chip stay 6-axis."""
from __future__ import annotations

import math
import socket
import subprocess
import sys
import os
import time
from pathlib import Path
from typing import Dict, List, Tuple

import numpy as np
import pytest

import fwcheck
import fwqemu
from conftest import ROOT, image
from imuq import eval as ev
from imuq import fwprofile
from imuq import protocol as P

BOARDS = ["qemu-m3", "qemu-m0"]
N_SAMPLES = 30_000  # 30 s of device time: the heading found, the magnet (16..20 s), the recovery
DIST_ON_US, DIST_OFF_US = 16_000_000, 20_000_000  # mk/firmware.mk FW_MAG_DIST (model ms = device ms from boot)
# firmware/boards/common/qemu_sim.c: the Earth's field (ENU, nT), the magnet (body axes, nT), the counts per uT
EARTH_NT = np.array([2179.0, 24905.0, -43301.0])
DIST_NT = np.array([60000.0, -40000.0, 30000.0])
DECLINATION_DEG = 5.0
COUNTS_PER_UT = 30.0
HEADING_VALID, HEADING_DISTURBED = 0x01, 0x02  # imuq/heading.h


def _collect(board: str, name: str, n: int, cal: bool) -> Tuple[List[P.Message], P.DecoderStats, Dict[str, int]]:
    s = fwqemu.start(image(board, name), board)
    seqs: Dict[str, int] = {}
    try:
        def raws(k: int):
            return lambda fr: sum(f.type == P.FrameType.RAW for f in fr) >= k
        assert s.read_until(raws(500), 60), "no stream from the firmware"
        if cal:
            # a calibration by command (identity scaled by 1 + 2^-16 on x: changes the counts' uT by a hair, so the
            # heading is unaffected), and a bad part
            cmds = P.magcal_commands((0.5, -0.25, 0.0), ((1.0 + 2 ** -16, 0, 0), (0, 1, 0), (0, 0, 1)))
            seqs["cal"] = [s.send(P.FrameType.SET_MAGCAL, c.pack()) for c in cmds]  # type: ignore[assignment]
            seqs["bad"] = s.send(P.FrameType.SET_MAGCAL, P.SetMagcal(4, 0, 0, 0).pack())
            seqs["query"] = s.send(P.FrameType.QUERY)
        assert s.read_until(raws(n), 180), "stream ended early"
        return fwqemu.messages(s.frames), s.decoder.stats, seqs
    finally:
        s.close()


@pytest.fixture(scope="module", params=BOARDS)
def run(request):
    msgs, stats, seqs = _collect(request.param, "imuq-mag", N_SAMPLES, True)
    return request.param, msgs, stats, seqs


def _quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    w1, x1, y1, z1 = a.T
    w2, x2, y2, z2 = b.T
    return np.stack([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2], axis=-1)


def _earth_to_body(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """R(q)^T v for body -> earth quaternions q (N, 4)."""
    w, x, y, z = q.T
    r = np.stack([np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
                  np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
                  np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1)], -2)
    return np.einsum("nji,j->ni", r, v)


def _magnetic_truth(t_us: np.ndarray) -> np.ndarray:
    """The profile's truth in the magnetic ENU frame the magnetometer defines (north = magnetic north: the true
    frame turned by the declination about up)."""
    q = fwprofile.truth(fwprofile.load("test"), t_us)
    h = math.radians(DECLINATION_DEG) / 2
    qd = np.tile([math.cos(h), 0.0, 0.0, math.sin(h)], (len(q), 1))
    return _quat_mul(qd, q)


def _heading_err_deg(est: np.ndarray, truth: np.ndarray) -> np.ndarray:
    """The error about earth up of est against truth (the earth-frame error rotation's vertical part), degrees."""
    conj = truth * np.array([1.0, -1.0, -1.0, -1.0])
    e = _quat_mul(est, conj)
    e *= np.where(e[:, :1] < 0, -1.0, 1.0)
    return np.degrees(2 * np.arctan2(e[:, 3], e[:, 0]))


def test_hello_raw_status_carry_the_magnetometer(run):
    board, msgs, stats, seqs = run
    assert stats.errors == 0, stats
    hello = msgs[0]
    assert isinstance(hello, P.Hello) and hello.reason == P.HELLO_BOOT and hello.board == board
    assert hello.protocol_version == P.PROTOCOL_VERSION == 3
    assert (hello.mag_chip, hello.mag_id, hello.mag_rate_hz, hello.mag_num, hello.mag_den) == \
        (P.MAG_QMC5883L, 0xFF, 100, 1, 30)
    assert hello.mag_cal == P.MAGCAL_IDENTITY
    texts = [m.text for m in msgs if isinstance(m, P.Text)]
    assert "qmc5883l: found, 100 Hz, 1/30 uT per count: 9-axis" in texts
    raws = [m for m in msgs if isinstance(m, P.RawSample)]
    assert all(r.mag_flags is not None for r in raws)
    assert np.all(np.diff([r.t_us for r in raws]) == 1000), "a sample was missed or duplicated"
    new = [r for r in raws if r.mag_new]
    gaps = np.diff([r.t_us for r in new])
    # 100 Hz: one reading every 10 ms (the poll finds it at the first sample after the chip's measurement)
    assert len(new) > 0.099 * len(raws) and set(gaps) <= {9000, 10000, 11000}, sorted(set(gaps))
    assert not any(r.mag_flags & (P.RAW_MAG_OVERFLOW | P.RAW_MAG_SKIPPED) for r in raws)
    assert all(r.mx == r.my == r.mz == 0 for r in raws if not r.mag_flags)
    status = [m for m in msgs if isinstance(m, P.Status)]
    assert len(status) >= 25 and all(st.has_mag and st.mag_sensor == P.SENSOR_OK for st in status)
    assert all(st.mag_errors == st.mag_overflows == st.mag_skipped == 0 for st in status)
    # each STATUS counts the readings given to the heading filter up to its sample
    for st in status[2:]:
        assert st.mag_samples == sum(1 for r in new if r.t_us <= st.t_us), st


def test_calibration_by_command(run):
    _, msgs, _, seqs = run
    acks = {m.cmd_seq: m for m in msgs if isinstance(m, P.Ack)}
    assert all(acks[s].result == P.ACK_OK and acks[s].cmd_type == P.FrameType.SET_MAGCAL for s in seqs["cal"])
    assert acks[seqs["bad"]].result == P.ACK_BAD_ARG
    want = tuple(v for c in P.magcal_commands((0.5, -0.25, 0.0), ((1.0 + 2 ** -16, 0, 0), (0, 1, 0), (0, 0, 1)))
                 for v in (c.v0, c.v1, c.v2))
    assert want[:4] == (32768, -16384, 0, 65537)
    query = [m for m in msgs if isinstance(m, P.Hello) and m.reason == P.HELLO_QUERY]
    assert len(query) == 1 and query[0].mag_cal == want
    status = [m for m in msgs if isinstance(m, P.Status)]
    assert msgs[0].mag_cal == P.MAGCAL_IDENTITY and status[-1].mag_cal == want  # the boot HELLO: identity


def test_model_is_the_earth_field_seen_from_the_true_attitude(run):
    """The simulated chip's counts are the Earth's field (and, from 16 s to 20 s, the magnet) in body axes at the
    profile's true attitude: checked where the body turns slowly enough that the reading's 0..2 ms age does not
    matter (the chip measures at its own instants, the firmware reads it at the next sample)."""
    _, msgs, _, _ = run
    new = [r for r in msgs if isinstance(r, P.RawSample) and r.mag_new]
    t = np.array([r.t_us for r in new], np.int64)
    got = np.array([[r.mx, r.my, r.mz] for r in new], np.float64)
    truth = fwprofile.truth(fwprofile.load("test"), t)
    b = _earth_to_body(truth, EARTH_NT)
    dist = (t >= DIST_ON_US) & (t < DIST_OFF_US)
    b[dist] += DIST_NT
    want = b * COUNTS_PER_UT / 1000.0
    # the attitude 2 ms earlier: where the two differ by less than a count, the age of the reading does not matter
    slow = np.max(np.abs(_earth_to_body(fwprofile.truth(fwprofile.load("test"), t - 2000), EARTH_NT)
                         * COUNTS_PER_UT / 1000.0 - want + (DIST_NT * COUNTS_PER_UT / 1000.0) * dist[:, None]),
                  axis=1) < 1.0
    assert slow.sum() > 0.3 * len(t)
    err = np.abs(got - want)[slow]
    assert err.max() <= 4 + 1.5, err.max()  # noise +-4 counts, rounding, the truth's float64 against Q2.30
    assert abs(err.mean() - 2.0) < 0.6  # uniform noise over [-4, 4]: mean |e| = 20/9
    norm_ut = np.linalg.norm(got, axis=1) / COUNTS_PER_UT
    assert np.all(np.abs(norm_ut[~dist] - 50.0) < 0.5)
    # the magnet adds 78 uT in body axes: the norm leaves 50 uT but for the attitudes where the sum happens to be
    # about as long
    assert np.mean(np.abs(norm_ut[dist] - 50.0) > 5.0) > 0.8


def test_nine_axis_heading_against_the_truth_and_the_magnet(run):
    board, msgs, _, _ = run
    ori = [m for m in msgs if isinstance(m, P.Orientation)]
    t = np.array([o.t_us for o in ori], np.int64)
    est = np.array([[o.w, o.x, o.y, o.z] for o in ori], np.float64) / 65536.0
    truth = _magnetic_truth(t)
    herr = _heading_err_deg(est, truth)
    status = [m for m in msgs if isinstance(m, P.Status)]
    valid = [st.t_us for st in status if st.heading_flags & HEADING_VALID]
    assert valid, "the heading never became magnetic"
    t_valid = valid[0]
    print(f"\n{board}: heading valid from t={t_valid / 1e6:.1f} s")
    # the magnet: flagged while it is on (after the filter's low-pass), not before, cleared after
    disturbed = [(st.t_us, bool(st.heading_flags & HEADING_DISTURBED)) for st in status]
    assert all(d for tt, d in disturbed if DIST_ON_US + 200_000 <= tt < DIST_OFF_US), disturbed
    assert not any(d for tt, d in disturbed if t_valid <= tt < DIST_ON_US), disturbed
    assert not any(d for tt, d in disturbed if tt >= DIST_OFF_US + 1_500_000), disturbed
    assert all(st.heading_flags & HEADING_VALID for st in status if st.t_us >= t_valid)
    # heading (and the whole attitude) against the truth in the magnetic frame
    after = t >= t_valid + 2_000_000
    before_magnet = after & (t < DIST_ON_US)
    held = (t >= DIST_ON_US) & (t < DIST_OFF_US)
    recovered = t >= DIST_OFF_US + 2_000_000
    for name, sel, rms_max in (("before the magnet", before_magnet, 3.0), ("magnet on (gyro only)", held, 4.0),
                               ("after the magnet", recovered, 3.0)):
        if not sel.any():
            continue
        rms = float(np.sqrt(np.mean(herr[sel] ** 2)))
        m = ev.evaluate(est[sel], truth[sel])
        print(f"{board} {name}: heading RMS {rms:.2f} deg max {np.abs(herr[sel]).max():.2f} deg, unaligned total "
              f"RMS {m['unaligned_rms_deg']:.2f} deg, inclination RMS {m['inclination_rms_deg']:.2f} deg")
        assert rms < rms_max and m["inclination_rms_deg"] < 0.5, (name, rms, m)
    assert recovered.any() and held.any()
    assert np.all(np.isfinite(est)) and np.all(np.abs(np.linalg.norm(est, axis=1) - 1) < 1e-3)


def _log_and_replay(board: str, name: str, tmp: Path, wall_s: float) -> Tuple[fwcheck.LogFile, fwcheck.LogFile,
                                                                               fwcheck.LogFile, str]:
    port = fwqemu.free_port()
    q = fwqemu.launch(image(board, name), board, port)
    env = dict(os.environ, PYTHONPATH=str(ROOT / "host"))
    out = tmp / "flight.csv"
    try:
        # QEMU waits for the client (wait=on): the log sees the boot
        r = subprocess.run([sys.executable, "-m", "imuq.cli", "log", f"socket://127.0.0.1:{port}", "-o", str(out),
                            "--raw", "--duration", str(wall_s), "--quiet"], capture_output=True, text=True, env=env,
                           timeout=120)
    finally:
        fwqemu.stop(q)
    assert r.returncode == 0 and "Traceback" not in r.stderr, r.stderr
    est = tmp / "est.csv"
    rr = subprocess.run([sys.executable, "-m", "imuq.cli", "replay", str(out.with_name("flight.raw.csv")), "-o",
                         str(est)], capture_output=True, text=True, env=env, timeout=120)
    assert rr.returncode == 0 and "Traceback" not in rr.stderr, rr.stderr
    return fwcheck.read_log(out), fwcheck.read_log(out.with_name("flight.raw.csv")), fwcheck.read_log(est), \
        rr.stdout + rr.stderr


@pytest.mark.parametrize("board", BOARDS)
@pytest.mark.parametrize("name,mag", [("imuq-mag", True), ("imuq-test", False)])
def test_log_and_replay_bit_for_bit(board, name, mag, tmp_path):
    """`imuq log --raw` then `imuq replay` of the raw log: the device's own quaternions at every logged orientation
    (9-axis with the magnetometer columns and the hello's scale and calibration; 6-axis as before without)."""
    log, raw, est, said = _log_and_replay(board, name, tmp_path, 8.0)
    assert ("raw_mx" in raw.header) == mag
    hello = fwcheck.hello_fields(raw.comments[1][1][len("hello: "):])
    assert hello["mag"] == ("qmc5883l" if mag else "none")
    assert "note:" not in said and "bit for bit" in said, said
    by_t = {fwcheck.t_us_of(row[0]): tuple(fwcheck.q16_of(v) for v in row[1:5]) for row in est.rows}
    recs = [(fwcheck.t_us_of(row[0]), tuple(fwcheck.q16_of(v) for v in row[1:5])) for row in log.rows]
    assert len(recs) > 200 and len(est.rows) == len(raw.rows)  # 2 s of device time at least: past the boot calibration
    bad = [t for t, q in recs if by_t.get(t) != q]
    assert not bad, f"{len(bad)} of {len(recs)} quaternions differ, first at t={bad[0]}"
    if mag:
        n_mag = sum(1 for row in raw.rows if int(row[-1]) & P.RAW_MAG_NEW)
        assert n_mag > 0.09 * len(raw.rows)


@pytest.mark.parametrize("board", BOARDS)
def test_out_of_range_readings_flagged_counted_and_not_used(board):
    """imuq-magsat: a 1.5 mT magnet on body x from 12 s to 14 s drives the chip out of its +-8 G range: every
    reading then carries the chip's OVL (RAW flag 0x02, counted in STATUS mag_overflows) and none reaches the
    heading filter: the heading is the gyro's meanwhile, finite, and magnetic again after."""
    on, off = 12_000_000, 14_000_000
    msgs, stats, _ = _collect(board, "imuq-magsat", 17_000, False)
    assert stats.errors == 0
    raws = [m for m in msgs if isinstance(m, P.RawSample)]
    read = [r for r in raws if r.mag_flags]
    inside = [r for r in read if on + 10_000 <= r.t_us < off]
    outside = [r for r in read if r.t_us < on or r.t_us >= off + 10_000]
    assert len(inside) > 190 and all(r.mag_flags & P.RAW_MAG_OVERFLOW and not r.mag_new for r in inside)
    assert all(r.mx == 32767 for r in inside)  # x clipped to the 16-bit range, as the chip does
    assert outside and all(r.mag_new and not r.mag_flags & P.RAW_MAG_OVERFLOW for r in outside)
    status = [m for m in msgs if isinstance(m, P.Status)]
    for st in status:
        assert st.mag_overflows == sum(1 for r in read if r.mag_flags & P.RAW_MAG_OVERFLOW and r.t_us <= st.t_us)
        assert st.mag_samples == sum(1 for r in read if r.mag_new and r.t_us <= st.t_us)
    assert status[-1].mag_overflows >= 190
    ori = [m for m in msgs if isinstance(m, P.Orientation)]
    t = np.array([o.t_us for o in ori], np.int64)
    est = np.array([[o.w, o.x, o.y, o.z] for o in ori], np.float64) / 65536.0
    herr = _heading_err_deg(est, _magnetic_truth(t))
    assert np.all(np.isfinite(est))
    for sel in ((t >= on) & (t < off), t >= off + 1_000_000):
        assert np.sqrt(np.mean(herr[sel] ** 2)) < 3.0, np.abs(herr[sel]).max()


def test_send_magcal_and_query_show_the_calibration():
    """`imuq send magcal ...` sets the device's calibration (its four parts, each ACKed) and `imuq send query` shows
    it (STATUS), as the device applies it; a bad argument is one line, before any link is opened."""
    board = "qemu-m3"
    env = dict(os.environ, PYTHONPATH=str(ROOT / "host"))
    port = fwqemu.free_port()
    q = fwqemu.launch(image(board, "imuq-mag"), board, port)
    try:
        time.sleep(0.5)
        url = f"socket://127.0.0.1:{port}"
        vals = ["1.5", "-2", "0.25", "1.01", "0", "0", "0", "0.99", "0.002", "0", "0.002", "1"]
        r = subprocess.run([sys.executable, "-m", "imuq.cli", "send", url, "magcal", *vals], capture_output=True,
                           text=True, env=env, timeout=60)
        assert r.returncode == 0 and "ok: SET_MAGCAL (4 parts)" in r.stdout, (r.stdout, r.stderr)
        r = subprocess.run([sys.executable, "-m", "imuq.cli", "send", url, "query"], capture_output=True, text=True,
                           env=env, timeout=60)
        assert r.returncode == 0, r.stderr
        want = ",".join(str(int(math.floor(float(v) * 65536 + 0.5))) for v in vals)
        assert f"calibration {want}" in r.stdout and "magnetometer: ok" in r.stdout, r.stdout
        assert f"magcal={want}" in r.stdout  # the QUERY's HELLO
    finally:
        fwqemu.stop(q)
    r = subprocess.run([sys.executable, "-m", "imuq.cli", "send", "socket://127.0.0.1:1", "magcal", "1", "2"],
                       capture_output=True, text=True, env=env, timeout=60)
    assert r.returncode != 0 and "Traceback" not in r.stderr and "12 numbers" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1, r.stderr
