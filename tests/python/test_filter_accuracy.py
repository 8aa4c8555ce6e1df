"""Accuracy of the gyro integrators and the 6-axis filter (issue 3), against float64 numpy references.

Noise-free inputs are generated here in closed form; reference orientations come from float64 numpy (the exact
closed form for a constant rate, exponential-map stepping of the same samples for coning), never from the code
under test.
"""
from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from imuq import csvio, sim
from imuq import eval as ev
from imuq import replay
from imuq._native import ahrs as A

DEG = math.pi / 180.0


def qmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    w1, x1, y1, z1 = np.moveaxis(a, -1, 0)
    w2, x2, y2, z2 = np.moveaxis(b, -1, 0)
    return np.stack([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2], axis=-1)


def angle_deg(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Rotation angle between unit quaternions (rows), degrees, robust for tiny angles."""
    a = np.asarray(a, np.float64)
    b = np.asarray(b, np.float64)
    a = a / np.linalg.norm(a, axis=-1, keepdims=True)
    b = b / np.linalg.norm(b, axis=-1, keepdims=True)
    conj = b * np.array([1.0, -1.0, -1.0, -1.0])
    d = qmul(conj, a)
    return np.degrees(2.0 * np.arctan2(np.linalg.norm(d[..., 1:], axis=-1), np.abs(d[..., 0])))


def expmap(rate: np.ndarray, dt_s: float) -> np.ndarray:
    """exp(rate*dt/2) per row, float64."""
    th = np.linalg.norm(rate, axis=-1) * dt_s
    half = th / 2.0
    k = np.where(th > 0, np.sin(half) / np.where(th > 0, th, 1.0), 0.5) * dt_s
    return np.column_stack([np.cos(half), rate * k[:, None]])


def constant_truth(rate: np.ndarray, seconds: float) -> np.ndarray:
    w = float(np.linalg.norm(rate))
    u = rate / w
    return np.concatenate([[math.cos(w * seconds / 2)], math.sin(w * seconds / 2) * u])


AXIS = np.array([1.0, 2.0, 3.0]) / math.sqrt(14.0)


@pytest.mark.parametrize("dps,n,limit", [(90.0, 10_000, 0.05), (0.1, 60_000, 0.01)])
def test_constant_rate_rate25_input(dps: float, n: int, limit: float) -> None:
    """Q16 integrator fed rate25 (rad/s x 2^25): final error vs the closed form of the rate actually fed."""
    r25 = np.round(AXIS * dps * DEG * 2 ** 25).astype(np.int32)
    fed = r25.astype(np.float64) / 2 ** 25
    q = A.imuq_integrate_run_q16(np.tile(r25, (n, 1)), np.full(n, 1000, np.uint32))
    truth = constant_truth(fed, n * 1e-3)
    err = float(angle_deg(q[-1] / 65536.0, truth))
    assert err <= limit
    # and against the nominal rate itself (the rate25 rounding is negligible)
    assert float(angle_deg(q[-1] / 65536.0, constant_truth(AXIS * dps * DEG, n * 1e-3))) <= limit
    qf = A.imuq_integrate_run_f32(np.tile(AXIS * dps * DEG, (n, 1)), np.full(n, 1000, np.uint32))
    assert float(angle_deg(qf[-1], constant_truth(AXIS * dps * DEG, n * 1e-3))) <= limit


@pytest.mark.parametrize("dps,n,rng", [(90.0, 10_000, 250), (0.1, 60_000, 250), (90.0, 10_000, 2000)])
def test_constant_rate_through_replay(dps: float, n: int, rng: int) -> None:
    """`imuq replay --mode gyro` path: SI samples quantised to counts; truth = closed form of the counts' rate
    (a sensor cannot report more than its counts)."""
    t = np.arange(n + 1) * 1e-3
    gyro = np.tile(AXIS * dps * DEG, (n + 1, 1))
    counts = replay.quantise(gyro, np.zeros_like(gyro), rng, 16)[:, 3:6].astype(np.float64)
    per = DEG / {250: 131.0, 500: 65.5, 1000: 32.8, 2000: 16.4}[rng]  # the datasheet sensitivity (sensor.h)
    fed = counts[0] * per
    for arith in ("q16", "f32"):
        q = replay.estimate(t, gyro if arith == "f32" else counts * per,
                            np.zeros_like(gyro), arith, "gyro", rng, 16)
        ref = constant_truth(fed if arith == "q16" else AXIS * dps * DEG, n * 1e-3)
        limit = 0.05 if dps > 1 else 0.01
        assert float(angle_deg(q[-1], ref)) <= limit, arith


def coning_rates(n: int, dt: float, beta_deg: float = 5.0, f_hz: float = 10.0) -> np.ndarray:
    """Body rates of classic coning (half-angle beta, frequency f), sampled at the interval midpoints."""
    om = 2 * math.pi * f_hz
    b = beta_deg * DEG
    tm = (np.arange(n) + 0.5) * dt
    return np.column_stack([om * math.sin(b) * np.cos(om * tm), om * math.sin(b) * np.sin(om * tm),
                            np.full(n, om * (1 - math.cos(b)))])


def test_coning_matches_float64_expmap() -> None:
    n, dt = 60_000, 1e-3
    rate = coning_rates(n, dt)
    r25 = np.round(rate * 2 ** 25).astype(np.int32)
    fed = r25.astype(np.float64) / 2 ** 25
    steps = expmap(fed, dt)
    ref = np.empty((n, 4))
    q = np.array([1.0, 0.0, 0.0, 0.0])
    for i in range(n):
        q = qmul(q, steps[i])
        ref[i] = q
    qq = A.imuq_integrate_run_q16(r25, np.full(n, 1000, np.uint32))
    err = angle_deg(qq[::50] / 65536.0, ref[::50])
    assert float(err.max()) <= 0.1
    assert float(angle_deg(qq[-1] / 65536.0, ref[-1])) <= 0.1
    qf = A.imuq_integrate_run_f32(rate, np.full(n, 1000, np.uint32))
    assert float(angle_deg(qf[::50], ref[::50]).max()) <= 0.1


def test_one_hour_mixed_rotation_keeps_unit_length() -> None:
    n = 3_600_000
    t = np.arange(n) * 1e-3
    rate = np.column_stack([2.0 * np.sin(2 * math.pi * 0.13 * t), 1.5 * np.sin(2 * math.pi * 0.071 * t + 1),
                            3.0 * np.cos(2 * math.pi * 0.031 * t)])
    r25 = np.round(rate * 2 ** 25).astype(np.int32)
    del rate
    q = A.imuq_integrate_run_q16(r25, np.full(n, 1000, np.uint32))
    norm = np.sqrt(np.sum((q.astype(np.float64) / 65536.0) ** 2, axis=1))
    assert float(np.abs(norm - 1.0).max()) <= 1e-4


def _run_profile(profile: str, seconds: float, seed: int = 1) -> dict:
    r = sim.simulate(profile, 1000, seconds, seed=seed)
    raw = np.hstack([r.raw_accel, r.raw_gyro]).astype(np.int16)
    dt = replay.dt_from_t_us(r.t_us)
    q16, _ = A.ahrs_q16_run(raw, dt, 2000, 16)
    f32, _ = A.ahrs_f32_run(raw, dt, 2000, 16)
    return {"q16": ev.evaluate(q16 / 65536.0, r.truth_q), "f32": ev.evaluate(f32.astype(np.float64), r.truth_q),
            "diff": ev.evaluate(q16 / 65536.0, f32.astype(np.float64))}


def test_filter_is_exact_on_consistent_data() -> None:
    """Drone manoeuvres (up to ~1000 deg/s), ideal sensor, no linear acceleration: gyro and accelerometer agree,
    so the filter must add no error of its own. The accelerometer is compared with the attitude *predicted to the
    same instant* (gyro step first); comparing it with the previous sample's attitude lags 1 ms (1 deg at
    1000 deg/s) and cost 0.1 deg RMS here."""
    s = sim.Simulator("drone", 1000, 20.0, 1, False, 2000, 16)
    s.motion.accel_sines = []
    s.motion.bursts = []
    s.motion.vibration = []
    r = s.next(20_000)
    raw = np.hstack([r.raw_accel, r.raw_gyro]).astype(np.int16)
    dt = replay.dt_from_t_us(r.t_us)
    q16, _ = A.ahrs_q16_run(raw, dt, 2000, 16)
    f32, _ = A.ahrs_f32_run(raw, dt, 2000, 16)
    assert ev.evaluate(q16 / 65536.0, r.truth_q)["inclination_rms_deg"] <= 0.01
    assert ev.evaluate(f32.astype(np.float64), r.truth_q)["inclination_rms_deg"] <= 0.01


def test_drone_profile_inclination() -> None:
    """The drone profile as a physical trajectory (dashes that brake and hold station, motor vibration; issue 20):
    imuq is no worse than VQF (vqf, default parameters) on inclination, 60 s seed 1 (measured: Q16 1.06 deg, VQF
    1.23 deg), and within 1.5 deg. The profile of issue 3 had unbraked velocity steps (2.44 deg, an xfail here)."""
    pytest.importorskip("vqf")
    import vqf
    res = _run_profile("drone", 60.0)
    r = sim.simulate("drone", 1000, 60.0, seed=1)
    ts = float(np.median(np.diff(r.t_us))) / 1e6
    v = vqf.VQF(ts).updateBatch(np.ascontiguousarray(r.gyro), np.ascontiguousarray(r.accel))["quat6D"]
    peer = ev.evaluate(np.asarray(v, np.float64), r.truth_q)["inclination_rms_deg"]
    assert res["q16"]["inclination_rms_deg"] <= min(1.5, peer), (res["q16"]["inclination_rms_deg"], peer)
    assert res["f32"]["inclination_rms_deg"] <= max(min(1.5, peer), res["q16"]["inclination_rms_deg"] + 1e-3)


@pytest.mark.parametrize("profile", ["drone", "static", "coning"])
def test_q16_and_f32_are_the_same_filter(profile: str) -> None:
    """The twins' inclinations agree sample by sample and their figures against truth agree; their headings may
    part slowly (heading is unobservable without a magnetometer: the small differences in the learned vertical
    bias integrate)."""
    res = _run_profile(profile, 30.0)
    assert res["diff"]["inclination_rms_deg"] <= 0.05
    assert abs(res["q16"]["inclination_rms_deg"] - res["f32"]["inclination_rms_deg"]) <= 0.05
    # the total includes the heading drift (8 deg after 30 s of coning): the figures agree to 2 % of it
    tq, tf = res["q16"]["total_rms_deg"], res["f32"]["total_rms_deg"]
    assert abs(tq - tf) <= max(0.05, 0.02 * tq), (tq, tf)


def test_q16_replay_raw_matches_the_batch_run_and_is_deterministic() -> None:
    # without the motor vibration, whose instantaneous 0.1-0.3 g tilts the first accelerometer sample
    r = sim.simulate("drone", 1000, 2.0, seed=3, vibration_g=0.0)
    raw = np.hstack([r.raw_accel, r.raw_gyro]).astype(np.int16)
    a = replay.replay_raw(raw, r.t_us, 2000, 16)
    b = replay.replay_raw(raw, r.t_us, 2000, 16)
    assert a.dtype == np.int32 and a.shape == (len(raw), 4)
    assert np.array_equal(a, b)
    # the first sample sets the attitude from gravity
    first = a[0] / 65536.0
    assert ev.evaluate(a[:1] / 65536.0, r.truth_q[:1])["inclination_max_deg"] < 1.0


def test_sensor_scale_is_exact() -> None:
    from fractions import Fraction
    for dps in A.GYRO_RANGES_DPS:
        s = A.gyro_scale(dps)
        lsb = {250: Fraction(131), 500: Fraction(131, 2), 1000: Fraction(164, 5), 2000: Fraction(82, 5)}[dps]
        exact = Fraction(math.pi) / 180 / lsb * 2 ** 40  # pi as the double: error < 1e-16 relative
        assert abs(Fraction(s) - exact) <= Fraction(1, 2) + exact * Fraction(1, 10 ** 15)
        for c in (-32768, -32767, -1, 0, 1, 13, 32767):
            v = A.gyro_to_rate25(c, dps)
            ex = Fraction(c) * s / 2 ** 15
            assert abs(Fraction(v) - ex) <= Fraction(1, 2)
            assert v == int(replay.rate25_from_counts(np.array([c]), dps)[0])


def _cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "imuq.cli", *args], capture_output=True, text=True)


def test_replay_command(tmp_path: Path) -> None:
    r = sim.simulate("slow", 200, 3.0, seed=2)
    src = tmp_path / "imu.csv"
    csvio.write_imu_csv(src, r.t, r.gyro, r.accel, comments=["a comment", "another"])
    for arith in ("q16", "f32"):
        for mode in ("ahrs", "gyro"):
            dst = tmp_path / f"est_{arith}_{mode}.csv"
            p = _cli("replay", str(src), "-o", str(dst), "--arith", arith, "--mode", mode)
            assert p.returncode == 0, p.stderr
            est = csvio.read_quat_csv(dst)
            assert len(est) == len(r.t) and np.allclose(est.t, r.t)
            if mode == "gyro":
                assert np.allclose(est.q[0], [1, 0, 0, 0])
            else:
                assert ev.evaluate(est.q, r.truth_q)["inclination_rms_deg"] < 2.0


@pytest.mark.parametrize("arith", ["q16", "f32"])
def test_replay_of_a_slow_constant_rate_ends_on_the_truth(tmp_path: Path, arith: str) -> None:
    """Issue 11: an SI CSV of a constant 0.1 deg/s for 60 s at 1 kHz through `imuq replay --mode gyro` ends within
    0.01 deg of the exact rotation on both paths (the Q16 path takes the SI rate at full precision: quantised to a
    pretend MPU-6050 at 2000 dps first, it ended 2.0 deg off)."""
    n = 60_000
    t = np.arange(n + 1) * 1e-3
    rate = AXIS * 0.1 * DEG
    src = tmp_path / "slow.csv"
    csvio.write_imu_csv(src, t, np.tile(rate, (n + 1, 1)), np.tile([0.0, 0.0, 9.80665], (n + 1, 1)))
    dst = tmp_path / "est.csv"
    p = _cli("replay", str(src), "-o", str(dst), "--arith", arith, "--mode", "gyro")
    assert p.returncode == 0, p.stderr
    est = csvio.read_quat_csv(dst)
    err = float(angle_deg(est.q[-1], constant_truth(rate, n * 1e-3)))
    assert err <= 0.01, err


def test_replay_malformed_line_writes_nothing(tmp_path: Path) -> None:
    src = tmp_path / "bad.csv"
    src.write_text("# c\nt,gx,gy,gz,ax,ay,az\n0,0,0,0,0,0,9.8\n0.001,0,0,x,0,0,9.8\n", encoding="utf-8")
    dst = tmp_path / "out.csv"
    p = _cli("replay", str(src), "-o", str(dst))
    assert p.returncode == 2
    assert ":4:" in p.stderr and "Traceback" not in p.stderr
    assert not dst.exists()
    assert [f.name for f in tmp_path.iterdir()] == ["bad.csv"]
