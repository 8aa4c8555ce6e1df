"""Magnetometer input of the host tools (imuq.magnetometer) and the 9-axis scoring of imuq.eval."""
from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from imuq import csvio, magnetometer as magin, rotation as rot
from clirun import one_line_error
from imuq.eval import ErrorStats, evaluate, nine_axis


def _blocks(t_us, m, size):
    for i in range(0, len(t_us), size):
        yield np.asarray(t_us[i:i + size], np.int64), np.asarray(m[i:i + size], np.float64)


def _reference_match(imu_t, mag_t, mag):
    """The rule, sample by sample: each magnetometer sample goes to the first IMU sample at or after it; the
    latest wins."""
    out = {}
    after = 0
    for t, m in zip(mag_t, mag):
        j = next((k for k, ti in enumerate(imu_t) if ti >= t), None)
        if j is None:
            after += 1
        else:
            out[j] = m
    return out, after


@settings(max_examples=60, deadline=None)
@given(st.lists(st.integers(0, 5000), min_size=1, max_size=60, unique=True),
       st.lists(st.integers(-500, 6000), min_size=0, max_size=60, unique=True),
       st.integers(1, 7), st.integers(1, 7))
def test_causal_match_is_the_rule_for_any_block_split(imu_t, mag_t, imu_block, mag_block) -> None:
    imu_t, mag_t = sorted(imu_t), sorted(mag_t)
    mag = np.arange(3 * len(mag_t), dtype=np.float64).reshape(-1, 3) + 1.0
    matcher = magin.MagMatcher(_blocks(mag_t, mag, mag_block))
    got_m, got_ok = [], []
    for i in range(0, len(imu_t), imu_block):
        m, ok = matcher.match(np.asarray(imu_t[i:i + imu_block], np.int64))
        got_m.append(m)
        got_ok.append(ok)
    c = matcher.finish()
    m, ok = np.concatenate(got_m), np.concatenate(got_ok)
    want, after = _reference_match(imu_t, mag_t, mag)
    assert sorted(np.flatnonzero(ok).tolist()) == sorted(want)
    for j, v in want.items():
        assert np.array_equal(m[j], v)
    assert c.used == len(want) and c.after_end == after
    assert c.total == len(mag_t) and c.superseded == len(mag_t) - len(want) - after


def test_unusable_samples_are_counted_not_fatal() -> None:
    mag = np.array([[1.0, 2.0, 3.0], [math.nan, 0, 0], [0.0, 0.0, 0.0], [math.inf, 1, 1], [4.0, 5.0, 6.0]])
    matcher = magin.MagMatcher(_blocks([0, 10, 20, 30, 40], mag, 2))
    m, ok = matcher.match(np.arange(0, 50, 10, dtype=np.int64))
    c = matcher.finish()
    assert ok.tolist() == [True, False, False, False, True]
    assert c.used == 2 and c.unusable == 3 and "3 unusable" in c.describe()
    m2, ok2 = magin.in_row(mag, magin.MagCounts())
    assert ok2.tolist() == ok.tolist() and np.all(np.isfinite(m2))


def test_mag_file_reads_empty_fields_as_nan(tmp_path) -> None:
    p = tmp_path / "mag.csv"
    p.write_text("# a magnetometer\nt,mx,my,mz\n0.0,1,2,3\n0.01,,,\n0.02,nan,1,1\n0.03,4,5,6\n")
    t, m = magin.read_mag_file(p)
    assert t.tolist() == [0, 10000, 20000, 30000]
    assert np.isnan(m[1]).all() and magin.usable(m).tolist() == [True, False, False, True]


def test_empty_field_elsewhere_is_still_an_error(tmp_path) -> None:
    p = tmp_path / "mag.csv"
    p.write_text("t,mx,my,mz\n,1,2,3\n")
    try:
        magin.read_mag_file(p)
    except csvio.CsvFormatError as exc:
        assert ":2:" in str(exc)
    else:
        raise AssertionError("an empty time was accepted")


@settings(max_examples=40, deadline=None)
@given(st.floats(-3.0, 3.0), st.floats(0.0, 0.5), st.integers(0, 2**31))
def test_heading_error_is_the_rotation_about_earth_z(psi: float, tilt: float, seed: int) -> None:
    rng = np.random.default_rng(seed)
    q = rot.normalize(rng.normal(size=(50, 4)))
    # e = q_z(psi): the estimate is the truth turned about earth z by psi
    ez = np.array([math.cos(psi / 2), 0.0, 0.0, math.sin(psi / 2)])
    est = rot.mul(np.broadcast_to(ez, q.shape), q)
    r = evaluate(est, q)
    assert abs(r["heading_rms_deg"] - abs(math.degrees(psi))) < 1e-6
    assert abs(r["unaligned_rms_deg"] - abs(math.degrees(psi))) < 1e-6
    assert r["inclination_rms_deg"] < 1e-6
    # a tilt about earth x adds no heading error to a pure tilt error
    ex = np.array([math.cos(tilt / 2), math.sin(tilt / 2), 0.0, 0.0])
    r2 = evaluate(rot.mul(np.broadcast_to(ex, q.shape), q), q)
    assert r2["heading_rms_deg"] < 1e-6 and abs(r2["inclination_rms_deg"] - math.degrees(tilt)) < 1e-6


def test_broad_nine_axis_figures_over_scored_samples_only() -> None:
    q = np.tile([1.0, 0.0, 0.0, 0.0], (4, 1))
    a = math.radians(10.0)
    est = np.array([[math.cos(a / 2), 0, 0, math.sin(a / 2)]] * 2 + [[0.0, 1.0, 0.0, 0.0]] * 2)
    s = ErrorStats()
    s.add(est, q, scored=[True, True, False, False])
    b = s.broad()
    assert abs(b["unaligned_total_rms_deg"] - 10.0) < 1e-9 and abs(b["heading_rms_deg"] - 10.0) < 1e-9
    assert b["total_rms_deg"] < 1e-9  # the 6-axis figure removes the mean heading


def test_nine_axis_mark() -> None:
    assert nine_axis(["imuq replay: arith=q16 mode=ahrs heading=magnetometer mag=columns", "frame: enu"])
    assert not nine_axis(["imuq replay: arith=q16 mode=ahrs", "heading=magnetometers"])


def test_eval_cli_scores_a_nine_axis_estimate_without_alignment(tmp_path, capsys) -> None:
    import json

    from imuq import cli
    rng = np.random.default_rng(3)
    truth = rot.normalize(rng.normal(size=(200, 4)))
    t = np.arange(200) * 0.01
    est = rot.mul(rot.yaw(math.radians(5.0)), truth)  # 5 deg of heading error, no tilt error
    csvio.write_quat_csv(tmp_path / "truth.csv", t, truth)
    csvio.write_quat_csv(tmp_path / "est6.csv", t, est)
    csvio.write_quat_csv(tmp_path / "est9.csv", t, est, comments=["imuq replay: heading=magnetometer mag=columns"])
    assert cli.main(["eval", str(tmp_path / "est9.csv"), str(tmp_path / "truth.csv"), "--json"]) == 0
    m = json.loads(capsys.readouterr().out)
    assert m["nine_axis"] == 1.0 and abs(m["unaligned_rms_deg"] - 5.0) < 1e-6
    assert abs(m["heading_rms_deg"] - 5.0) < 1e-6 and m["inclination_rms_deg"] < 1e-6
    assert cli.main(["eval", str(tmp_path / "est9.csv"), str(tmp_path / "truth.csv")]) == 0
    out = capsys.readouterr().out
    assert "total RMS          5.0000 deg  (2 acos|e_w|)" in out and "heading RMS        5.0000 deg" in out
    assert "heading-aligned" not in out
    # the same file without the mark is a 6-axis estimate: its heading is aligned away ...
    assert cli.main(["eval", str(tmp_path / "est6.csv"), str(tmp_path / "truth.csv")]) == 0
    assert "heading-aligned" in capsys.readouterr().out
    # ... unless --nine-axis says otherwise
    assert cli.main(["eval", str(tmp_path / "est6.csv"), str(tmp_path / "truth.csv"), "--nine-axis"]) == 0
    assert "total RMS          5.0000 deg  (2 acos|e_w|)" in capsys.readouterr().out


def test_plot_takes_the_magnetometer(tmp_path) -> None:
    from imuq import cli
    from imuq.plot import series_from_file
    imu, truth = tmp_path / "imu.csv", tmp_path / "truth.csv"
    assert cli.main(["sim", "--profile", "slow", "--duration", "5", "--rate", "100", "-o", str(imu), "--truth",
                     str(truth), "--mag", "--inclination", "64", "--no-noise"]) == 0
    # the truth as the estimate: the dip seen through it is the field's, the norm its strength
    s = series_from_file(truth, mag_path=imu)
    assert s.mag_norm is not None and s.mag_dip is not None and s.mag_norm.n == 500
    _, norm = s.mag_norm.points()
    _, dip = s.mag_dip.points()
    assert np.allclose(norm, 50.0, atol=1e-6) and np.allclose(dip, 64.0, atol=1e-6)
    assert cli.main(["plot", str(truth), "--mag", str(imu), "-o", str(tmp_path / "p.png")]) == 0
    assert (tmp_path / "p.png").stat().st_size > 1000
    # a file without the columns: one line, no image
    assert cli.main(["plot", str(truth), "--mag", str(truth), "-o", str(tmp_path / "q.png")]) == 2
    assert not (tmp_path / "q.png").exists()


def _sim_files(tmp_path, seconds: float = 20.0):
    from imuq import cli
    imu, truth, mag = tmp_path / "imu.csv", tmp_path / "truth.csv", tmp_path / "mag.csv"
    assert cli.main(["sim", "--profile", "drone", "--duration", str(seconds), "--rate", "500", "-o", str(imu),
                     "--truth", str(truth), "--mag", "--mag-output", str(mag), "--mag-rate", "500",
                     "--seed", "2"]) == 0
    return imu, truth, mag


def test_replay_with_the_magnetometer_is_the_binding_nine_axis_run(tmp_path) -> None:
    """imuq replay of an IMU CSV with mx,my,mz gives the Q16 quaternions of heading.Filter9.run_si bit for bit, says
    heading=magnetometer, and a separate file with the same samples gives the same estimate."""
    from clirun import imuq as run
    from imuq._native import heading
    from imuq.replay import dt_from_t_us
    imu, truth, mag = _sim_files(tmp_path)
    r = run("replay", str(imu), "-o", str(tmp_path / "e9.csv"))
    assert r.returncode == 0, r.stderr
    assert "9-axis: 10000 magnetometer samples used" in r.stderr
    est = csvio.read_quat_csv(tmp_path / "e9.csv")
    assert nine_axis(est.comments)
    cols, _ = csvio.read_columns(imu, csvio.IMU_COLUMNS + magin.MAG_COLUMNS)
    t_us = np.rint(cols["t"] * 1e6).astype(np.int64)
    q, _, hflags = heading.Filter9("q16").run_si(np.column_stack([cols[c] for c in ("gx", "gy", "gz")]),
                                                 np.column_stack([cols[c] for c in ("ax", "ay", "az")]),
                                                 dt_from_t_us(t_us),
                                                 np.column_stack([cols[c] for c in magin.MAG_COLUMNS]))
    assert np.array_equal(np.rint(est.q * 65536).astype(np.int64), q.astype(np.int64))
    assert np.any(hflags & heading.FLAG["VALID"])  # the drone turns: the field is accepted
    # a separate file (its own noise stream) is fused too
    r = run("replay", str(imu), "--no-mag", "--mag", str(mag), "-o", str(tmp_path / "e9f.csv"))
    assert r.returncode == 0 and nine_axis(csvio.read_quat_csv(tmp_path / "e9f.csv").comments), r.stderr
    # the columns' own samples from a separate file at the IMU's times: the same estimate
    same = tmp_path / "same.csv"
    same.write_text("t,mx,my,mz\n" + "".join(f"{t!r},{x!r},{y!r},{z!r}\n" for t, x, y, z in
                                             zip(cols["t"].tolist(), cols["mx"].tolist(), cols["my"].tolist(),
                                                 cols["mz"].tolist())))
    r = run("replay", str(imu), "--no-mag", "--mag", str(same), "-o", str(tmp_path / "e9s.csv"))
    assert r.returncode == 0, r.stderr
    assert np.array_equal(csvio.read_quat_csv(tmp_path / "e9s.csv").q, est.q)
    # 6-axis with --no-mag: not marked, and the heading is the 6-axis filter's
    r = run("replay", str(imu), "--no-mag", "-o", str(tmp_path / "e6.csv"))
    assert r.returncode == 0 and not nine_axis(csvio.read_quat_csv(tmp_path / "e6.csv").comments)
    # columns and a file at once: one line
    r = run("replay", str(imu), "--mag", str(mag), "-o", str(tmp_path / "x.csv"))
    assert "add --no-mag" in one_line_error(r) and not (tmp_path / "x.csv").exists()


def test_replay_counts_unusable_magnetometer_values(tmp_path) -> None:
    from clirun import imuq as run
    imu, truth, mag = _sim_files(tmp_path, 4.0)
    lines = imu.read_text().splitlines()
    head = next(i for i, ln in enumerate(lines) if ln.startswith("t,"))
    for k in (5, 6, 7):  # empty fields: no magnetometer on those rows
        p = lines[head + k].split(",")
        lines[head + k] = ",".join(p[:7] + ["", "", ""])
    p = lines[head + 9].split(",")
    lines[head + 9] = ",".join(p[:7] + ["nan", p[8], p[9]])
    imu.write_text("\n".join(lines) + "\n")
    r = run("replay", str(imu), "-o", str(tmp_path / "e.csv"))
    assert r.returncode == 0, r.stderr
    assert "1996 magnetometer samples used, 4 unusable" in r.stderr
    assert "# magnetometer: 1996 magnetometer samples used, 4 unusable" in (tmp_path / "e.csv").read_text()
    assert len(csvio.read_quat_csv(tmp_path / "e.csv")) == 2000
    # a separate file at its own rate: superseded and after-the-end samples counted too
    m = tmp_path / "m.csv"
    m.write_text("t,mx,my,mz\n0.0001,1,2,3\n0.0002,1,2,3\n0.0031,,,\n0.01,nan,1,1\n99,1,1,1\n")
    r = run("replay", str(imu), "--no-mag", "--mag", str(m), "-o", str(tmp_path / "f.csv"))
    assert r.returncode == 0, r.stderr
    assert ("1 magnetometer samples used, 2 unusable (nan, inf, empty or zero), skipped, 1 superseded by a later "
            "one before the same IMU sample, 1 after the last IMU sample") in r.stderr
    bad = tmp_path / "bad.csv"
    bad.write_text("t,mx,my,mz\n0,1,2,x\n")
    assert f"{bad}:2:" in one_line_error(run("replay", str(imu), "--no-mag", "--mag", str(bad), "-o",
                                              str(tmp_path / "g.csv")))
    assert not (tmp_path / "g.csv").exists()


def test_replay_modes_with_magnetometer_columns(tmp_path) -> None:
    from clirun import imuq as run
    from imuq import cli
    imu = tmp_path / "imu.csv"
    assert cli.main(["sim", "--profile", "static", "--duration", "1", "--rate", "200", "-o", str(imu), "--mag"]) == 0
    # the gyro integrator reads the gyro alone: the columns are no obstacle
    r = run("replay", str(imu), "--mode", "gyro", "-o", str(tmp_path / "g.csv"))
    assert r.returncode == 0 and not nine_axis(csvio.read_quat_csv(tmp_path / "g.csv").comments)
    assert "add --no-mag" in one_line_error(run("replay", str(imu), "--quantize", "-o", str(tmp_path / "q.csv")))
    assert run("replay", str(imu), "--quantize", "--no-mag", "-o", str(tmp_path / "q.csv")).returncode == 0
    assert "--mode ahrs" in one_line_error(run("replay", str(imu), "--no-mag", "--mode", "gyro", "--mag", str(imu),
                                               "-o", str(tmp_path / "h.csv")))
