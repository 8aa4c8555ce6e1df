"""imuq magcal: the ellipsoid fit recovers a known hard/soft iron; too little of the sphere is refused."""
from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from clirun import imuq, one_line_error
from imuq import magcal


def _recording(seed: int, n: int, noise_ut: float, field_ut: float = 48.0):
    """Directions over the whole sphere, distorted by a random SPD soft iron and a random hard iron."""
    rng = np.random.default_rng(seed)
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    a = rng.normal(size=(3, 3))
    q, _ = np.linalg.qr(a)
    axes = rng.uniform(0.7, 1.4, size=3)
    soft = q @ np.diag(axes) @ q.T                  # SPD: what the sensor makes of the true field
    offset = rng.uniform(-60.0, 60.0, size=3)
    raw = (field_ut * d) @ soft.T + offset + noise_ut * rng.normal(size=(n, 3))
    return raw, offset, soft, field_ut * d


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**31), st.floats(0.0, 0.5))
def test_known_ellipsoid_is_recovered(seed: int, noise_ut: float) -> None:
    raw, offset, soft, true_field = _recording(seed, 1500, noise_ut)
    cal = magcal.fit(raw)
    # tolerances: offset within 0.1 uT + 0.5 noise; the calibrated field a sphere within 0.2 uT + 2 noise RMS
    assert np.max(np.abs(cal.offset - offset)) < 0.1 + 0.5 * noise_ut
    m = cal.apply(raw)
    assert cal.residual_rms_ut < 0.05 + 1.5 * noise_ut
    assert abs(float(np.mean(np.linalg.norm(m, axis=1))) - cal.field_ut) < 0.05 + noise_ut
    # the calibration undoes the soft iron up to a scale and a rotation: M soft = r R with R a rotation
    k = cal.matrix @ soft
    u, s, vt = np.linalg.svd(k)
    assert np.max(s) / np.min(s) < 1.0 + 0.003 + 0.01 * noise_ut
    # symmetric M (no rotation added): calibrated directions stay where the distorted ones point on average
    assert np.allclose(cal.matrix, cal.matrix.T)
    assert cal.coverage > 0.9


def test_q16_is_the_rounded_parameters() -> None:
    raw, *_ = _recording(1, 600, 0.1)
    cal = magcal.fit(raw)
    q = cal.q16()
    assert len(q["offset"]) == 3 and len(q["matrix"]) == 9
    assert np.max(np.abs(np.array(q["offset"]) / 65536.0 - cal.offset)) <= 0.5 / 65536
    assert np.max(np.abs(np.array(q["matrix"]) / 65536.0 - cal.matrix.reshape(-1))) <= 0.5 / 65536


@pytest.mark.parametrize("plane", ["xy", "tilted"])
def test_one_plane_is_refused(plane: str) -> None:
    rng = np.random.default_rng(4)
    a = rng.uniform(0, 2 * np.pi, 2000)
    d = np.column_stack([np.cos(a), np.sin(a), np.zeros_like(a)])
    if plane == "tilted":  # a cone: the sensor turned about one axis that is not along the field
        d = np.column_stack([0.8 * np.cos(a), 0.8 * np.sin(a), np.full_like(a, 0.6)])
    raw = 50 * d + np.array([10.0, -5.0, 3.0]) + 0.2 * rng.normal(size=d.shape)
    with pytest.raises(magcal.MagcalError, match="of the sphere"):
        magcal.fit(raw)


def test_coverage_of_a_great_circle_and_the_sphere() -> None:
    a = np.linspace(0, 2 * np.pi, 5000)
    ring = np.column_stack([np.cos(a), np.sin(a), np.zeros_like(a)])
    assert magcal.coverage(ring) < 0.25
    rng = np.random.default_rng(0)
    assert magcal.coverage(rng.normal(size=(5000, 3))) == 1.0


def _write(path, raw, extra_rows=""):
    lines = ["t,mx,my,mz"] + [f"{0.01 * k:.2f},{float(x)!r},{float(y)!r},{float(z)!r}" for k, (x, y, z) in enumerate(raw)]
    path.write_text("\n".join(lines) + "\n" + extra_rows)


def test_cli_writes_the_parameters_and_refuses_overwrite(tmp_path) -> None:
    raw, offset, _, _ = _recording(7, 800, 0.2)
    log = tmp_path / "mag.csv"
    _write(log, raw, "8.00,nan,1,1\n8.01,,,\n")
    out = tmp_path / "cal.json"
    r = imuq("magcal", str(log), "-o", str(out))
    assert r.returncode == 0, r.stderr
    assert "residual RMS" in r.stdout and "coverage" in r.stdout and "2 unusable" in r.stdout
    d = json.loads(out.read_text())
    assert np.max(np.abs(np.array(d["offset_ut"]) - offset)) < 0.3
    assert np.array(d["matrix"]).shape == (3, 3) and d["samples"] == 800 and d["unusable_samples"] == 2
    before = out.read_text()
    r = imuq("magcal", str(log), "-o", str(out))
    assert "exists: add --force" in one_line_error(r) and out.read_text() == before
    assert imuq("magcal", str(log), "-o", str(out), "--force").returncode == 0


def test_cli_refuses_a_flat_recording_in_one_line(tmp_path) -> None:
    a = np.linspace(0, 6 * np.pi, 600)
    raw = np.column_stack([40 * np.cos(a) + 5, 40 * np.sin(a), np.full_like(a, -30.0)])
    log = tmp_path / "flat.csv"
    _write(log, raw)
    r = imuq("magcal", str(log), "-o", str(tmp_path / "cal.json"))
    assert "of the sphere's directions" in one_line_error(r) and not (tmp_path / "cal.json").exists()
    # the IMU CSV without magnetometer columns: one line naming what is missing
    imu = tmp_path / "imu.csv"
    imu.write_text("t,gx,gy,gz,ax,ay,az\n0,0,0,0,0,0,9.8\n")
    assert "'mx'" in one_line_error(imuq("magcal", str(imu), "-o", str(tmp_path / "c.json")))


def test_sim_magcal_replay_eval_end_to_end(tmp_path) -> None:
    """A magnetometer with hard iron (imuq sim), calibrated by imuq magcal, fused by imuq replay --magcal: the
    offset is found and the 9-axis error falls well below the uncalibrated one's."""
    p = {k: str(tmp_path / f"{k}.csv") for k in ("imu", "truth", "mag", "raw9", "cal9")}
    r = imuq("sim", "--profile", "drone", "--duration", "40", "--rate", "500", "-o", p["imu"], "--truth", p["truth"],
             "--mag-output", p["mag"], "--mag-rate", "100", "--mag-hard-iron", "12,-30,8", "--seed", "3")
    assert r.returncode == 0, r.stderr
    cal = str(tmp_path / "cal.json")
    assert imuq("magcal", p["mag"], "-o", cal).returncode == 0
    assert np.max(np.abs(np.array(json.loads(open(cal).read())["offset_ut"]) - [12, -30, 8])) < 0.5
    for out, extra in (("raw9", []), ("cal9", ["--magcal", cal])):
        r = imuq("replay", p["imu"], "--mag", p["mag"], *extra, "-o", p[out])
        assert r.returncode == 0, r.stderr
    err = {}
    for out in ("raw9", "cal9"):
        r = imuq("eval", p[out], p["truth"], "--json")
        m = json.loads(r.stdout)
        assert m["nine_axis"] == 1.0
        err[out] = m["unaligned_rms_deg"]
    assert err["cal9"] < 6.0 and err["cal9"] < err["raw9"] / 3, err
    bad = tmp_path / "bad.json"
    bad.write_text('{"offset_ut": [1, 2], "matrix": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}')
    line = one_line_error(imuq("replay", p["imu"], "--mag", p["mag"], "--magcal", str(bad), "-o",
                               str(tmp_path / "x.csv")))
    assert "offset_ut must be 3" in line and not (tmp_path / "x.csv").exists()


@settings(max_examples=15, deadline=None)
@given(st.integers(0, 2**31))
def test_a_disturbance_during_the_recording_is_left_out(seed: int) -> None:
    raw, offset, soft, _ = _recording(seed, 2000, 0.3)
    rng = np.random.default_rng(seed)
    k0 = int(rng.integers(0, 1800))
    push = rng.normal(size=3)
    raw[k0:k0 + 200] += 20.0 * push / np.linalg.norm(push)  # a magnet nearby for 10 % of the recording
    cal = magcal.fit(raw)
    assert np.max(np.abs(cal.offset - offset)) < 0.5
    assert 150 <= cal.outliers <= 260 and cal.samples == 2000 - cal.outliers
    assert cal.residual_rms_ut < 0.6
