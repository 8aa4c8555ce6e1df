"""The simulator: exact truth, consistent gyro/accel, sensor model, determinism, CLI."""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from imuq import cli, csvio, rotation as rot, sim

DEG = math.pi / 180


def integrate_expmap(q0: np.ndarray, gyro: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Reference: each sample's rate held over the interval since the previous sample, float64 exp map."""
    out = np.empty((len(t), 4))
    q = q0.copy()
    out[0] = q
    steps = rot.from_rotvec(gyro[1:] * np.diff(t)[:, None])
    for k in range(1, len(t)):
        q = rot.mul(q, steps[k - 1])
        q /= np.linalg.norm(q)
        out[k] = q
    return out


@pytest.mark.parametrize("profile,duration", [("static", 3), ("slow", 10), ("drone", 12), ("coning", 3),
                                              ("drift", 20), ("constant", 5)])
def test_integrating_ideal_gyro_reproduces_truth(profile: str, duration: float) -> None:
    r = sim.simulate(profile, 500, duration, seed=1, noise=False)
    est = integrate_expmap(r.truth_q[0], r.gyro, r.t)
    err = rot.angle_between(est, r.truth_q)
    assert err.max() < 1e-9, f"{profile}: exp-map integration of the ideal gyro is off truth by {err.max()} rad"


@pytest.mark.parametrize("profile", list(sim.PROFILES))
def test_analytic_body_rate_is_the_derivative_of_truth(profile: str) -> None:
    motion = sim.make_motion(profile, 10.0, seed=2)
    t = np.linspace(0.0, 9.9, 2001)
    h = 1e-6
    qdot = (motion.quat(t + h) - motion.quat(t - h)) / (2 * h)
    w_num = 2 * rot.mul(rot.conj(motion.quat(t)), qdot)[:, 1:]
    w = motion.body_rate(t)
    assert np.max(np.abs(w - w_num)) < 1e-6 * (1 + np.max(np.abs(w)))


def test_ideal_gyro_is_the_mean_rate_over_each_interval() -> None:
    # without the motor vibration the motion is smooth on the scale of a sample interval
    r = sim.simulate("drone", 1000, 10, seed=4, noise=False, vibration_g=0.0)
    motion = sim.make_motion("drone", 10, seed=4, vibration_g=0.0)
    mid = motion.body_rate(r.t - 0.0005)
    # the increment's rotation vector differs from the midpoint rate only at second order in dt
    assert np.max(np.abs(r.gyro - mid)) < 2e-3
    assert np.max(np.linalg.norm(r.gyro, axis=1)) > 5  # and the profile really moves
    # with it (lines near 170 and 340 Hz at 1 kHz), the sample is the mean over the interval, not the midpoint
    r = sim.simulate("drone", 1000, 2, seed=4, noise=False)
    motion = sim.make_motion("drone", 2, seed=4)
    sub = (np.arange(64) + 0.5) / 64
    mean = np.mean([motion.body_rate(r.t[1:] - 1e-3 + 1e-3 * u) for u in sub], axis=0)
    assert np.max(np.abs(r.gyro[1:] - mean)) < 2e-3


def test_accelerometer_at_rest_reads_gravity_in_body_frame() -> None:
    r = sim.simulate("static", 200, 2, noise=False, tremor_deg=0.0, roll_deg=0.0, pitch_deg=0.0)
    # static still has its small tremor acceleration; level and still: (0, 0, g) up to it
    assert np.allclose(r.accel, [0.0, 0.0, sim.G], atol=0.05)
    r = sim.simulate("constant", 200, 3, noise=False, rate_dps=40.0)
    expect = rot.rotate_inv(r.truth_q, [0.0, 0.0, sim.G])
    assert np.allclose(r.accel, expect, atol=1e-12, rtol=0)
    assert np.allclose(np.linalg.norm(r.accel, axis=1), sim.G, atol=1e-12)
    # tilted by roll 30 deg about x: gravity appears on +y and z
    r = sim.simulate("static", 100, 1, noise=False, tremor_deg=0.0, roll_deg=30.0, pitch_deg=0.0)
    assert np.allclose(r.accel.mean(axis=0), [0.0, sim.G * math.sin(30 * DEG), sim.G * math.cos(30 * DEG)],
                       atol=0.02)


@settings(max_examples=100)
@given(axis=st.tuples(*[st.floats(-1, 1)] * 3).filter(lambda a: np.linalg.norm(a) > 0.1),
       rate=st.floats(-1500, 1500), hz=st.sampled_from([100.0, 250.0, 300.0, 1000.0]))
def test_constant_profile_closed_form(axis: tuple, rate: float, hz: float) -> None:
    r = sim.simulate("constant", hz, 0.5, noise=False, axis=axis, rate_dps=rate)
    u = np.asarray(axis) / np.linalg.norm(axis)
    expect = rot.from_rotvec(np.outer(r.t, u * rate * DEG))
    assert np.max(rot.angle_between(r.truth_q, expect)) < 1e-12
    assert np.allclose(r.gyro, u * rate * DEG, atol=1e-9)


def test_profiles_have_their_character() -> None:
    def peak_dps(r: sim.SimResult) -> float:
        return float(np.degrees(np.linalg.norm(r.true_gyro, axis=1)).max())
    drone = sim.simulate("drone", 1000, 30, noise=False)
    assert 850 < peak_dps(drone) < 1100
    g = np.linalg.norm(drone.accel, axis=1) / sim.G
    assert g.max() > 1.5 and g.min() < 0.6  # linear-acceleration bursts
    assert peak_dps(sim.simulate("slow", 200, 60, noise=False)) < 30
    assert peak_dps(sim.simulate("drift", 50, 600, noise=False)) < 2
    assert peak_dps(sim.simulate("static", 1000, 5, noise=False)) < 5
    coning = sim.simulate("coning", 1000, 1, noise=False)
    tilt = np.degrees(np.arccos(rot.rotate(coning.truth_q, [0, 0, 1.0])[:, 2]))
    assert np.allclose(tilt, 5.0, atol=1e-9)
    # every profile starts at heading 0 (so an accelerometer-initialised filter starts on truth's heading)
    for name in sim.PROFILES:
        q0 = sim.simulate(name, 100, 0.01, noise=False).truth_q[0]
        yaw0 = math.atan2(2 * (q0[0] * q0[3] + q0[1] * q0[2]), 1 - 2 * (q0[2] ** 2 + q0[3] ** 2))
        assert abs(yaw0) < 1e-12, name


def test_deterministic_by_seed() -> None:
    a = sim.simulate("drone", 500, 5, seed=7)
    b = sim.simulate("drone", 500, 5, seed=7)
    c = sim.simulate("drone", 500, 5, seed=8)
    for f in ("gyro", "accel", "raw_gyro", "raw_accel", "truth_q", "t_us"):
        assert np.array_equal(getattr(a, f), getattr(b, f)), f
    assert not np.array_equal(a.gyro, c.gyro)
    assert not np.array_equal(a.truth_q, c.truth_q)  # the drone schedule is seeded too
    ideal = sim.simulate("drone", 500, 5, seed=7, noise=False)
    assert np.array_equal(ideal.truth_q, a.truth_q)  # same motion with and without noise
    # a longer run extends a shorter one unchanged
    longer = sim.simulate("drone", 500, 9, seed=7)
    assert np.array_equal(longer.gyro[:len(a)], a.gyro)


def test_blocks_concatenate_to_one_run() -> None:
    s = sim.Simulator("slow", 400, seed=5)
    parts = [s.next(n) for n in (1, 399, 250, 350)]
    whole = sim.simulate("slow", 400, 2.5, seed=5)
    for f in ("gyro", "accel", "truth_q", "t_us", "gyro_bias"):
        assert np.array_equal(np.concatenate([getattr(p, f) for p in parts]), getattr(whole, f)), f


@pytest.mark.parametrize("rng_dps,lsb_per_dps", [(250, 131.0), (500, 65.5), (1000, 32.8), (2000, 16.4)])
def test_gyro_lsb_is_the_datasheet_sensitivity(rng_dps: int, lsb_per_dps: float) -> None:
    # PS-MPU-6000A rev 3.4 section 6.1 (the contract of lib/include/imuq/sensor.h)
    assert sim.gyro_lsb(rng_dps) == pytest.approx(DEG / lsb_per_dps, rel=1e-15)


@pytest.mark.parametrize("rng_g,lsb_per_g", [(2, 16384), (4, 8192), (8, 4096), (16, 2048)])
def test_accel_lsb_is_exact_ratio(rng_g: int, lsb_per_g: int) -> None:
    assert sim.accel_lsb(rng_g) == sim.G / lsb_per_g


def test_quantisation_and_saturation() -> None:
    r = sim.simulate("drone", 1000, 20, seed=3, gyro_range_dps=250, accel_range_g=2, burst_g=2.5)
    assert r.raw_gyro.dtype == np.int16 and r.raw_accel.dtype == np.int16
    assert np.array_equal(r.gyro, r.raw_gyro * sim.gyro_lsb(250))  # reported = counts * LSB exactly
    assert np.array_equal(r.accel, r.raw_accel * sim.accel_lsb(2))
    assert r.raw_gyro.max() == 32767 and r.raw_gyro.min() == -32768  # 1000 deg/s flips clip at 250 deg/s
    assert r.raw_accel.max() == 32767 or r.raw_accel.min() == -32768  # dashes beyond 2 g clip
    ideal = sim.simulate("drone", 1000, 20, seed=3, noise=False, gyro_range_dps=2000)
    lsb = sim.gyro_lsb(2000)
    assert np.array_equal(ideal.gyro, ideal.true_gyro)  # unquantised without noise
    assert np.array_equal(ideal.raw_gyro, np.round(ideal.true_gyro / lsb).astype(np.int16))
    assert np.abs(ideal.raw_gyro).max() < 32767  # no clipping at 2000 deg/s


@settings(max_examples=300)
@given(v=st.floats(-3e4, 3e4), rng_dps=st.sampled_from(sim.GYRO_RANGES_DPS))
def test_quantize_rounds_to_nearest_and_saturates(v: float, rng_dps: int) -> None:
    lsb = sim.gyro_lsb(rng_dps)
    c = int(sim.quantize(np.array([v * DEG]), lsb)[0])
    exact = v * DEG / lsb
    if -32768.5 < exact < 32767.5:
        assert abs(c - exact) <= 0.5 + 1e-9
    else:
        assert c == (32767 if exact > 0 else -32768)


def test_noise_matches_datasheet_density() -> None:
    hz = 1000.0
    r = sim.simulate("static", hz, 20, seed=11)
    err = r.gyro - r.true_gyro * 1.0  # scale error is tiny at rest; bias is removed by the mean below
    resid = err - r.gyro_bias
    sigma = 0.005 * DEG * math.sqrt(hz / 2)
    assert np.allclose(resid.std(axis=0), math.sqrt(sigma ** 2 + sim.gyro_lsb(2000) ** 2 / 12), rtol=0.06)
    a_sigma = 400e-6 * sim.G * math.sqrt(hz / 2)
    a_resid = r.accel - r.true_accel
    assert np.allclose(a_resid.std(axis=0), math.sqrt(a_sigma ** 2 + sim.accel_lsb(16) ** 2 / 12), rtol=0.06)
    # the bias is there and drifts
    assert np.all(np.abs(r.gyro_bias[-1] - r.gyro_bias[0]) > 0)
    assert np.allclose(err.mean(axis=0), r.gyro_bias.mean(axis=0), atol=3 * sigma / math.sqrt(len(r)) + 1e-4)


def test_timestamps_are_integer_microseconds() -> None:
    r = sim.simulate("slow", 300, 1)
    assert r.t_us.dtype == np.int64
    assert set(np.diff(r.t_us).tolist()) == {3333, 3334}
    assert np.array_equal(r.t, r.t_us / 1e6)
    assert len(r) == 300


def test_bad_arguments() -> None:
    with pytest.raises(ValueError, match="unknown profile"):
        sim.simulate("nope", 100, 1)
    with pytest.raises(ValueError, match="gyro range"):
        sim.simulate("slow", 100, 1, gyro_range_dps=300)
    with pytest.raises(ValueError, match="accel range"):
        sim.simulate("slow", 100, 1, accel_range_g=3)
    with pytest.raises(ValueError, match="rate"):
        sim.simulate("slow", 0, 1)
    with pytest.raises(ValueError, match="no parameter"):
        sim.simulate("slow", 100, 1, rate_dps=3)
    with pytest.raises(ValueError, match="axis"):
        sim.simulate("constant", 100, 1, axis=(0, 0, 0))


def test_cli_writes_lossless_files(tmp_path, capsys) -> None:
    imu, truth, raw = tmp_path / "imu.csv", tmp_path / "truth.csv", tmp_path / "raw.csv"
    rc = cli.main(["sim", "--profile", "coning", "--rate", "250", "--duration", "2", "-o", str(imu),
                   "--truth", str(truth), "--raw", str(raw), "--seed", "3", "--gyro-range", "500",
                   "--accel-range", "4", "--param", "half_angle_deg=10"])
    assert rc == 0
    r = sim.simulate("coning", 250, 2, seed=3, gyro_range_dps=500, accel_range_g=4, half_angle_deg=10)
    d = csvio.read_imu_csv(imu)
    assert d.comments[0].startswith("imuq sim profile=coning")
    assert np.array_equal(d.t, r.t) and np.array_equal(d.gyro, r.gyro) and np.array_equal(d.accel, r.accel)
    q = csvio.read_quat_csv(truth)
    assert np.array_equal(q.q, r.truth_q)
    t_us, rg, ra = csvio.read_raw_csv(raw)
    assert np.array_equal(t_us, r.t_us) and np.array_equal(rg, r.raw_gyro) and np.array_equal(ra, r.raw_accel)


def test_cli_errors(tmp_path, capsys) -> None:
    assert cli.main(["sim", "--profile", "bogus", "--duration", "1", "-o", str(tmp_path / "a.csv")]) == 2
    assert "unknown profile 'bogus'" in capsys.readouterr().err
    assert cli.main(["sim", "--profile", "constant", "--duration", "1", "--param", "axis=0,0,0",
                     "-o", str(tmp_path / "a.csv")]) == 2
    assert "axis" in capsys.readouterr().err
    assert cli.main(["sim", "--profile", "slow", "--duration", "1",
                     "-o", str(tmp_path / "missing-dir" / "a.csv")]) == 2
    assert "cannot write" in capsys.readouterr().err
    assert not (tmp_path / "a.csv").exists()
    with pytest.raises(SystemExit):
        cli.main(["sim", "--profile", "slow", "--duration", "nan", "-o", str(tmp_path / "a.csv")])
    assert "positive finite" in capsys.readouterr().err


@pytest.mark.parametrize("profile", list(sim.PROFILES))
def test_specific_force_is_the_trajectory_second_derivative(profile: str) -> None:
    """Issue 20: every profile is a trajectory: lin_acc = p'' and velocity = p' (central differences of the
    closed-form position), and the accelerometer reads R^T (p'' + g z)."""
    motion = sim.make_motion(profile, 30.0, seed=2, **({"vibration_g": 0.0} if profile == "drone" else {}))
    t = np.linspace(0.01, 29.9, 3001)
    h = 1e-4
    p = [motion.position(t + k * h) for k in (-1, 0, 1)]
    v_num = (p[2] - p[0]) / (2 * h)
    a_num = (p[2] - 2 * p[1] + p[0]) / (h * h)
    v, a = motion.velocity(t), motion.lin_acc(t)
    assert np.max(np.abs(v - v_num)) < 1e-5 * (1 + np.max(np.abs(v)))
    assert np.max(np.abs(a - a_num)) < 1e-3 * (1 + np.max(np.abs(a)))
    q = motion.quat(t)
    assert np.allclose(motion.specific_force(t, q), rot.rotate_inv(q, a + sim.G * np.array([0, 0, 1.0])))


def test_drone_accelerates_brakes_and_holds_station() -> None:
    """Position and velocity stay bounded over a long flight (every dash is followed by one back), and the
    vehicle is at rest (translation) between dashes."""
    m = sim.make_motion("drone", 600.0, seed=5, vibration_g=0.0)
    t = np.arange(0, 600.0, 0.01)
    p, v = m.position(t), m.velocity(t)
    assert np.max(np.linalg.norm(p, axis=1)) < 2.0 and np.max(np.linalg.norm(v, axis=1)) < 4.0
    assert np.max(np.linalg.norm(m.lin_acc(t), axis=1)) > 0.9 * 1.5 * sim.G * 0.3  # dashes happen
    # the mean velocity over the flight is ~0: no drift away from the station
    assert np.linalg.norm(v.mean(axis=0)) < 0.05
    m.accel_sines = []  # the hover sway aside, each dash starts and ends at rest
    for b in m.bursts:
        assert np.allclose(m.velocity(np.array([b.t0, b.t0 + b.dur])), 0.0, atol=1e-12)


def test_motor_vibration_is_a_spectrum_at_the_sample_rate() -> None:
    """The drone's accelerometer carries the motor lines near 170 Hz (and 340 Hz) at 1 kHz; at 285.7 Hz they
    alias to |f - k fs| as a real sampled sensor would."""
    def spectrum(hz: float) -> tuple:
        # the vibration as sampled: the same flight with and without it
        r = sim.simulate("drone", hz, 20.0, seed=1, noise=False)
        hover = sim.simulate("drone", hz, 20.0, seed=1, noise=False, vibration_g=0.0)
        a = (r.accel - hover.accel)[:, 2]
        f = np.fft.rfftfreq(len(a), 1.0 / hz)
        return f, np.abs(np.fft.rfft(a * np.hanning(len(a))))
    f, s = spectrum(1000.0)
    top = f[np.argsort(s)[-8:]]
    assert np.all(((top > 150) & (top < 190)) | ((top > 310) & (top < 370))), top
    rate = 1e6 / 3500
    f, s = spectrum(rate)
    peak = f[int(np.argmax(s))]
    aliases = [abs(m * 170.0 * k - n * rate) for k in (1, 2) for m in (0.94, 0.98, 1.02, 1.06) for n in range(4)]
    assert min(abs(peak - a) for a in aliases) < 2.0, peak
    r = sim.simulate("drone", 1000, 20.0, seed=1, noise=False)
    hover = sim.simulate("drone", 1000, 20.0, seed=1, noise=False, vibration_g=0.0)
    rms = float(np.sqrt(np.mean(np.sum((r.accel - hover.accel) ** 2, axis=1)))) / sim.G
    assert 0.08 < rms < 0.12  # 0.1 g RMS of vibration


def test_magnetometer_reads_the_field_in_body_axes() -> None:
    f = sim.MagField(field_ut=48.0, inclination_deg=65.0, declination_deg=10.0)
    b = f.reference()
    assert abs(float(np.linalg.norm(b)) - 48.0) < 1e-12
    assert abs(math.degrees(math.atan2(-b[2], math.hypot(b[0], b[1]))) - 65.0) < 1e-12  # dip down
    assert abs(math.degrees(math.atan2(b[0], b[1])) - 10.0) < 1e-12  # east of north
    r = sim.simulate("slow", 100, 30, seed=3, noise=False, mag_field=f)
    assert np.allclose(r.mag, rot.rotate_inv(r.truth_q, b), atol=1e-12)
    noisy = sim.simulate("slow", 100, 30, seed=3, mag_field=f)
    assert 0.25 < float(np.std(noisy.mag - noisy.true_mag)) < 0.35  # 0.3 uT white noise
    assert np.array_equal(noisy.truth_q, r.truth_q)  # the magnetometer does not change the motion


def test_disturbance_events_change_strength_and_dip_then_leave() -> None:
    ev = sim.mag_events(120.0, 3, 30.0, seed=4)
    assert len(ev) == 3 and all(0 <= e.t0 and e.t0 + e.dur <= 120.0 for e in ev)
    assert ev == sim.mag_events(120.0, 3, 30.0, seed=4) and ev != sim.mag_events(120.0, 3, 30.0, seed=5)
    f = sim.MagField(events=ev)
    t = np.arange(0, 120, 0.05)
    n = np.linalg.norm(f.earth(t), axis=1)
    inside = f.disturbed(t)
    assert np.allclose(n[~inside], 50.0) and np.max(np.abs(n[inside] - 50.0)) > 5.0
    a = sim.simulate("static", 100, 20, seed=4)
    b = sim.simulate("static", 100, 20, seed=4, mag_field=f)
    assert np.array_equal(a.gyro, b.gyro) and np.array_equal(a.accel, b.accel)


def test_hard_and_soft_iron_of_the_sensor_model() -> None:
    soft = (1.1, 0.05, 0.0, 0.05, 0.9, 0.0, 0.0, 0.0, 1.0)
    model = sim.SensorModel(mag_hard_iron_ut=(20.0, -10.0, 5.0), mag_soft_iron=soft, mag_noise_ut=0.0)
    r = sim.simulate("slow", 50, 10, seed=1, sensor=model)
    expect = r.true_mag @ np.asarray(soft).reshape(3, 3).T + np.array([20.0, -10.0, 5.0])
    assert np.allclose(r.mag, expect, atol=1e-12)
    assert sim.SensorModel().ideal().mag_soft_iron == (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)


def test_cli_writes_the_magnetometer_columns_and_file(tmp_path, capsys) -> None:
    from imuq import magnetometer as magin
    imu, mag, truth = tmp_path / "imu.csv", tmp_path / "mag.csv", tmp_path / "truth.csv"
    assert cli.main(["sim", "--profile", "slow", "--duration", "4", "--rate", "200", "-o", str(imu), "--truth",
                     str(truth), "--mag", "--mag-output", str(mag), "--mag-rate", "50", "--inclination", "70",
                     "--declination", "-5", "--no-noise"]) == 0
    cols, comments = csvio.read_columns(imu, csvio.IMU_COLUMNS + magin.MAG_COLUMNS)
    assert any("inclination_deg=70" in c for c in comments)
    q = csvio.read_quat_csv(truth).q
    f = sim.MagField(inclination_deg=70.0, declination_deg=-5.0)
    m = np.column_stack([cols[c] for c in magin.MAG_COLUMNS])
    assert np.allclose(m, rot.rotate_inv(q, f.reference()), atol=1e-9)
    t_us, mm = magin.read_mag_file(mag)
    assert len(t_us) == 200 and t_us[1] == 20000
    # the separate file's samples at 50 Hz are the IMU's at the same instants (ideal sensor)
    assert np.allclose(mm, m[::4], atol=1e-9)
    # the IMU CSV without --mag keeps the 6-axis header
    assert cli.main(["sim", "--profile", "static", "--duration", "1", "-o", str(tmp_path / "six.csv")]) == 0
    csvio.read_imu_csv(tmp_path / "six.csv")
    assert cli.main(["sim", "--profile", "static", "--duration", "1", "-o", str(tmp_path / "x.csv"),
                     "--mag-output", str(mag)]) == 2
    assert "exists" in capsys.readouterr().err
