"""PX4 ULog in (imuq.ulog, imuq replay/eval/plot FLIGHT.ulg): frames FRD/NED -> FLU/ENU, the log's own times,
what is missing or wrong in one line, and the real logs of ../shared/data/px4-ulog when they are there."""
from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Tuple

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import ulogfile
from clirun import imuq, one_line_error
from imuq import csvio, sim, ulog
from imuq import rotation as rot
from imuq._native.convention import to_convention_f32

ROOT = Path(__file__).resolve().parents[2]
# shared/ beside the clone, as CI lays it out ($IMUQ_SHARED: another place of that folder)
SHARED = Path(os.environ.get("IMUQ_SHARED", ROOT.parent / "shared")) / "data" / "px4-ulog"
SAMPLE = SHARED / "sample.ulg"


def drone(seconds: float = 6.0, rate: int = 250) -> sim.SimResult:
    return sim.simulate("drone", rate_hz=rate, duration_s=seconds, seed=3)


def flight(tmp_path: Path, r: sim.SimResult, t0_us: int = 5_000_000) -> Tuple[Path, Path, np.ndarray]:
    """The simulation as PX4 would log it (FRD body, NED earth, float32; the attitude at every 4th sample) and as
    an imuq IMU CSV of the same float32 values in FLU."""
    t_us = r.t_us.astype(np.int64) + t0_us
    frd = np.array([1.0, -1.0, -1.0])
    g32, a32 = (r.gyro * frd).astype(np.float32), (r.accel * frd).astype(np.float32)
    q_ned = to_convention_f32(r.truth_q, "ned").astype(np.float64)
    path = tmp_path / "flight.ulg"
    ulogfile.write_flight(path, t_us, g32, a32, t_us[::4], q_ned[::4].astype(np.float32))
    csv = tmp_path / "imu.csv"
    csvio.write_imu_csv(csv, t_us / 1e6, g32.astype(np.float64) * frd, a32.astype(np.float64) * frd)
    return path, csv, t_us


def rows(path: Path) -> np.ndarray:
    return np.array([[float(x) for x in ln.split(",")] for ln in path.read_text().splitlines()
                     if ln and not ln.startswith("#") and not ln.startswith("t,")])


@pytest.mark.parametrize("arith", ["q16", "f32"])
def test_replay_of_a_ulog_is_the_replay_of_its_samples_in_flu(tmp_path: Path, arith: str) -> None:
    """The ULog's FRD samples, turned to FLU, give bit for bit what the same samples in an imuq CSV give: the frame
    conversion and the log's own times are the only difference."""
    path, csv, t_us = flight(tmp_path, drone())
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    r = imuq("replay", str(path), "-o", str(a), "--arith", arith)
    assert r.returncode == 0, r.stderr
    assert "IMU from sensor_combined: 1500 samples at 250.0 Hz" in r.stderr and "FRD -> FLU" in r.stderr
    assert imuq("replay", str(csv), "-o", str(b), "--arith", arith).returncode == 0
    ra, rb = rows(a), rows(b)
    assert ra.shape == (1500, 5)
    np.testing.assert_array_equal(ra, rb)
    np.testing.assert_array_equal(np.rint(ra[:, 0] * 1e6).astype(np.int64), t_us)  # the log's times


def test_eval_against_the_logs_attitude_is_eval_against_truth(tmp_path: Path) -> None:
    """vehicle_attitude (NED/FRD, the truth here) is turned into ENU/FLU: the estimate's differences to it are its
    errors against the truth (interpolated between the attitude's samples: within a few thousandths of a degree)."""
    r_sim = drone()
    path, csv, t_us = flight(tmp_path, r_sim)
    est, truth = tmp_path / "est.csv", tmp_path / "truth.csv"
    assert imuq("replay", str(path), "-o", str(est)).returncode == 0
    csvio.write_quat_csv(truth, t_us / 1e6, r_sim.truth_q)
    a = imuq("eval", str(est), str(path), "--json")
    b = imuq("eval", str(est), str(truth), "--json")
    assert a.returncode == 0 and b.returncode == 0, a.stderr + b.stderr
    ma, mb = json.loads(a.stdout), json.loads(b.stdout)
    assert ma["samples"] == mb["samples"] - 3  # after the last attitude sample: no reference
    assert abs(ma["inclination_rms_deg"] - mb["inclination_rms_deg"]) < 0.02
    assert abs(ma["total_rms_deg"] - mb["total_rms_deg"]) < 0.05
    assert ma["inclination_rms_deg"] > 0.01  # a real difference is measured, not zero by construction
    assert 0 < ma["heading_diff_rms_deg"] <= ma["total_rms_deg"] + 1e-9
    text = imuq("eval", str(est), str(path))
    assert "reference          flight.ulg: vehicle_attitude (timestamp_sample)" in text.stdout
    assert "heading diff RMS" in text.stdout


@pytest.mark.parametrize("frame", ["enu", "ned", "nwu"])
def test_reference_turned_by_the_heading_mean_has_none_left(tmp_path: Path, frame: str) -> None:
    """What imuq plot does to overlay the curves: the reference turned by the heading difference's circular mean
    has (almost) no mean left, in every frame convention, and the same spread."""
    r_sim = drone(3.0)
    path, _, _ = flight(tmp_path, r_sim)
    est = tmp_path / "est.csv"
    assert imuq("replay", str(path), "-o", str(est), "--frame", frame).returncode == 0
    # the estimate turned 40 deg away in heading, so that there is a mean to remove
    a = ulog.write_reference_on(est, path, tmp_path / "r1.csv", turn_deg=40.0)
    b = ulog.write_reference_on(est, path, tmp_path / "r2.csv", turn_deg=40.0 + a.heading_offset_deg)
    assert abs(a.heading_offset_deg + 40.0) < 2.0
    assert abs(b.heading_offset_deg) < 1e-3
    assert abs(a.heading_rms_deg - b.heading_rms_deg) < 1e-3


def test_a_known_roll_and_yaw_in_frd_show_in_flu_enu(tmp_path: Path) -> None:
    """PX4 FRD: +1 rad/s about x is right wing down (a positive roll, about x in FLU too); +1 rad/s about z (down)
    turns clockwise seen from above: in ENU the yaw decreases. Gyro integration only, 0.5 s each."""
    n = 250
    t = np.arange(2 * n, dtype=np.int64) * 2000
    g = np.zeros((2 * n, 3), np.float32)
    g[1:n, 0] = 1.0       # roll for 0.5 s
    g[n + 1:, 2] = 1.0    # then yaw (down) for 0.5 s
    a = np.tile(np.array([0, 0, -9.80665], np.float32), (2 * n, 1))  # at rest: specific force up = -z in FRD
    path = tmp_path / "turns.ulg"
    ulogfile.write_flight(path, t, g, a)
    out = tmp_path / "q.csv"
    assert imuq("replay", str(path), "-o", str(out), "--mode", "gyro", "--arith", "f32").returncode == 0
    q = rows(out)[:, 1:]
    roll = rot.from_axis_angle([1.0, 0.0, 0.0], 0.498)  # 249 intervals of 2 ms at +1 rad/s
    np.testing.assert_allclose(q[n - 1], roll, atol=2e-6)  # about +x, the angle of the logged rate
    # the yaw about the earth's vertical after the roll: q = yaw(-1 rad/s about ENU z, body z is tilted) ...
    # checked in the body: the last step's rotation q[k-1]^-1 q[k] is about body FLU -z
    d = rot.mul(rot.conj(q[-2]), q[-1])
    axis = d[1:] / np.linalg.norm(d[1:])
    np.testing.assert_allclose(axis * np.sign(d[0]), [0.0, 0.0, -1.0], atol=1e-4)


def test_gaps_and_dropouts_are_reported_not_filled(tmp_path: Path) -> None:
    r_sim = drone(2.0)
    t_us = r_sim.t_us.astype(np.int64)
    t_us[300:] += 100_000  # 0.1 s missing after sample 300
    path = tmp_path / "gap.ulg"
    frd = np.array([1.0, -1.0, -1.0])
    ulogfile.write_flight(path, t_us, (r_sim.gyro * frd).astype(np.float32), (r_sim.accel * frd).astype(np.float32),
                          extra=[ulogfile._msg(b"O", (100).to_bytes(2, "little"))])
    out = tmp_path / "est.csv"
    r = imuq("replay", str(path), "-o", str(out))
    assert r.returncode == 0, r.stderr
    assert "1 gaps in the IMU's time (0.104 s in all" in r.stderr
    assert "the logger reported 1 dropouts (0.100 s in all)" in r.stderr
    assert len(rows(out)) == len(t_us)  # every logged sample, none invented


def test_per_sensor_topics_when_there_is_no_sensor_combined(tmp_path: Path) -> None:
    n = 500
    t = 1_000_000 + np.arange(n, dtype=np.int64) * 4000
    fields = [("uint64_t", "timestamp"), ("uint64_t", "timestamp_sample"), ("float", "x"), ("float", "y"),
              ("float", "z")]
    path = tmp_path / "pers.ulg"
    with open(path, "wb") as fh:
        w = ulogfile.UlogWriter(fh, {"sensor_gyro": fields, "sensor_accel": fields})
        g = w.rows("sensor_gyro", n)
        g["timestamp"], g["timestamp_sample"], g["x"] = t + 50, t, 0.5
        a = w.rows("sensor_accel", n)
        a["timestamp"], a["timestamp_sample"], a["z"] = t + 50, t - 100, -9.80665
        w.write(g)
        w.write(a)
    out = tmp_path / "est.csv"
    r = imuq("replay", str(path), "-o", str(out), "--mode", "gyro", "--arith", "f32")
    assert r.returncode == 0, r.stderr
    assert "IMU from sensor_gyro + sensor_accel: 500 samples" in r.stderr
    q = rows(out)[:, 1:]
    assert q[-1, 1] > 0.4  # a positive roll about x, FRD x = FLU x: 0.5 rad/s for about 2 s


# ---- bad input: one line, exit 2, nothing written ------------------------------------------------------------
def bad_cases(tmp_path: Path) -> dict:
    path, _, _ = flight(tmp_path, drone(2.0))
    data = path.read_bytes()
    cases = {}
    cases["truncated"] = tmp_path / "truncated.ulg"
    cases["truncated"].write_bytes(data[:200])   # inside the definitions: no data message
    cases["corrupt"] = tmp_path / "corrupt.ulg"
    cases["corrupt"].write_bytes(data[:16] + bytes([0xFF]) * 64 + data[80:])
    no_imu = tmp_path / "no_imu.ulg"
    with open(no_imu, "wb") as fh:
        w = ulogfile.UlogWriter(fh, {"vehicle_attitude": ulogfile.VEHICLE_ATTITUDE})
        r = w.rows("vehicle_attitude", 10)
        r["timestamp"] = np.arange(10) * 1000
        r["q"] = [1, 0, 0, 0]
        w.write(r)
    cases["no_imu"] = no_imu
    back = tmp_path / "backwards.ulg"
    t = np.arange(100, dtype=np.int64) * 4000
    t[50] = t[48]
    ulogfile.write_flight(back, t, np.zeros((100, 3), np.float32), np.tile([0, 0, -9.8], (100, 1)).astype(np.float32))
    cases["backwards"] = back
    slow = tmp_path / "slow.ulg"  # the IMU at 1 Hz, as PX4 logs sensor_gyro by default
    t = np.arange(30, dtype=np.int64) * 1_000_000
    ulogfile.write_flight(slow, t, np.zeros((30, 3), np.float32), np.tile([0, 0, -9.8], (30, 1)).astype(np.float32))
    cases["slow"] = slow
    return cases


def test_bad_ulogs_give_one_line_and_no_output(tmp_path: Path) -> None:
    cases = bad_cases(tmp_path)
    expect = {"truncated": "no IMU samples: sensor_combined defined but without data (a log cut short, or damaged)",
              "corrupt": "not a readable ULog", "no_imu": "no IMU topic: the log has neither "
              "sensor_combined nor both sensor_gyro and sensor_accel", "slow": "sensor_combined is logged at 1.0 Hz (median interval): too slow", "backwards": "sensor_combined sample 51: "
              "timestamp 192000 us goes back from the previous one (196000 us)"}
    for name, path in cases.items():
        out = tmp_path / f"{name}.csv"
        line = one_line_error(imuq("replay", str(path), "-o", str(out)))
        assert line.startswith("imuq: ") or "imuq" in line, line
        assert str(path) in line, line
        assert expect[name] in line, (name, line)
        assert not out.exists(), name
        assert not list(tmp_path.glob(f".{name}.csv*")), name  # no temporary file left either


def test_eval_and_plot_against_a_ulog_without_attitude_say_so(tmp_path: Path) -> None:
    r_sim = drone(2.0)
    path = tmp_path / "noatt.ulg"
    frd = np.array([1.0, -1.0, -1.0])
    ulogfile.write_flight(path, r_sim.t_us.astype(np.int64), (r_sim.gyro * frd).astype(np.float32),
                          (r_sim.accel * frd).astype(np.float32))
    est = tmp_path / "est.csv"
    assert imuq("replay", str(path), "-o", str(est)).returncode == 0
    msg = "no vehicle_attitude topic: the log has no autopilot attitude to compare with"
    assert msg in one_line_error(imuq("eval", str(est), str(path)))
    png = tmp_path / "p.png"
    assert msg in one_line_error(imuq("plot", str(est), "--truth", str(path), "-o", str(png)))
    assert not png.exists()


def test_frd_to_flu_is_the_librarys_signed_permutation() -> None:
    v = np.array([[1.0, 2.0, 3.0], [-0.5, 0.25, -9.81]])
    np.testing.assert_array_equal(ulog.frd_to_flu(v), v * [1, -1, -1])
    q = rot.normalize(np.array([[0.9, 0.1, -0.3, 0.2], [0.1, 0.7, 0.2, -0.6]]))
    back = ulog.ned_frd_to_enu_flu(to_convention_f32(q, "ned").astype(np.float64))
    np.testing.assert_allclose(np.abs(np.sum(back * q, axis=1)), 1.0, atol=1e-6)


# ---- the real logs ----------------------------------------------------------------------------------------------
needs_shared = pytest.mark.skipif(not SAMPLE.exists(), reason=f"no ../shared/data/px4-ulog beside the repository "
                                                              f"(looked for {SAMPLE.name} there)")


@needs_shared
def test_real_px4_log_agrees_with_ekf2(tmp_path: Path) -> None:
    """sample.ulg (AUAV-X2.1, moved by hand): imuq's 6-axis Q16 filter agrees with PX4's EKF2 in inclination within
    a quarter of a degree RMS (measured 0.135) and in heading, once its constant offset is removed, within half a
    degree RMS (0.24): docs/PERFORMANCE.md."""
    est = tmp_path / "est.csv"
    r = imuq("replay", str(SAMPLE), "-o", str(est))
    assert r.returncode == 0, r.stderr
    assert "IMU from sensor_combined: 17070 samples" in r.stderr
    assert "the logger reported 4 dropouts" in r.stderr and "magnetometer" in r.stderr
    m = json.loads(imuq("eval", str(est), str(SAMPLE), "--json").stdout)
    assert m["samples"] > 17000
    assert m["inclination_rms_deg"] < 0.25
    assert m["heading_diff_rms_deg"] < 0.5
    png = tmp_path / "px4.png"
    assert imuq("plot", str(est), "--truth", str(SAMPLE), "-o", str(png)).returncode == 0
    assert png.stat().st_size > 10_000


@needs_shared
def test_real_sitl_log_with_per_topic_timestamps(tmp_path: Path) -> None:
    events = SHARED / "sample_px4_events.ulg"
    est = tmp_path / "est.csv"
    r = imuq("replay", str(events), "-o", str(est), "--arith", "f32")
    assert r.returncode == 0, r.stderr
    assert "7783 samples" in r.stderr and "IMU_INTEG_RATE = 250 Hz" in r.stderr
    m = json.loads(imuq("eval", str(est), str(events), "--json").stdout)
    assert m["inclination_rms_deg"] < 1.0 and math.isfinite(m["heading_diff_rms_deg"])


@settings(max_examples=60, deadline=None)
@given(st.floats(-3.1, 3.1), st.lists(st.floats(-1, 1), min_size=4, max_size=4).filter(
    lambda v: sum(x * x for x in v) > 0.01))
def test_heading_difference_is_the_turn_about_the_vertical(theta: float, q: list) -> None:
    """q_est = turn(theta about the earth's z) q_ref: the heading difference is theta, whatever q_ref's tilt."""
    ref = rot.normalize(np.array([q]))
    est = rot.mul(rot.from_axis_angle(np.array([0.0, 0.0, 1.0]), theta), ref)
    assert abs(float(ulog.heading_difference(est, ref)[0]) - theta) < 1e-9


def test_reference_is_not_interpolated_outside_it_or_across_a_gap() -> None:
    t = np.array([0, 10_000, 20_000, 1_020_000, 1_030_000], np.int64)  # a 1 s gap after 20 ms
    q = rot.from_axis_angle(np.array([0.0, 0.0, 1.0]), np.linspace(0, 0.4, 5))
    ref = ulog.Reference(t, q, "timestamp_sample")
    at = ulog.reference_at(ref, np.array([-1, 0, 5_000, 20_000, 500_000, 1_025_000, 1_030_000, 1_030_001]))
    ok = np.isfinite(at[:, 0])
    assert ok.tolist() == [False, True, True, True, False, True, True, False]
    np.testing.assert_allclose(at[1], q[0], atol=1e-12)
    np.testing.assert_allclose(at[3], q[2], atol=1e-12)
    mid = rot.from_axis_angle(np.array([0.0, 0.0, 1.0]), 0.05)  # halfway between the first two
    np.testing.assert_allclose(at[2], mid, atol=1e-4)


def test_plot_against_a_ulog_draws_the_heading_difference(tmp_path: Path) -> None:
    """The reference's curves (roll/pitch/yaw) and the signed heading difference are in the plot's series, the
    latter equal to heading_difference of the two files row for row (no bucket merging at this length)."""
    from imuq.plot import series_from_file
    r_sim = drone(2.0)
    path, _, _ = flight(tmp_path, r_sim)
    est, ref_csv = tmp_path / "est.csv", tmp_path / "ref.csv"
    assert imuq("replay", str(path), "-o", str(est)).returncode == 0
    ulog.write_reference_on(est, path, ref_csv)
    s = series_from_file(est, ref_csv, truth_label="PX4 EKF2")
    assert {"truth_roll", "truth_pitch", "truth_yaw", "err_heading"} <= set(s.curves)
    e, r = csvio.read_quat_csv(est), csvio.read_quat_csv(ref_csv)
    ok = np.isfinite(r.q[:, 0])
    want = np.degrees(ulog.heading_difference(e.q[ok], r.q[ok]))
    _, got = s.curves["err_heading"].points()
    np.testing.assert_allclose(got[np.isfinite(got)], want, atol=1e-9)
    assert "err_heading" not in series_from_file(est, ref_csv).curves  # a truth file: no such curve
