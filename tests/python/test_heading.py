"""The heading module and the magnetometer calibration through the binding: the calibration and the unit
conversion against exact arithmetic (fractions), the 9-axis filter's contract on a simulated turning body (north
found, no magnetometer = the 6-axis filter bit for bit, unusable rows rejected and flagged), and the real-data
regression on BROAD trials 32 and 28 (a magnet on the IMU; a magnet beside the path) at their measured figures."""
from __future__ import annotations

import os
import sys
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation as R

from imuq._native import ahrs, heading

ROOT = Path(__file__).resolve().parents[2]
BROAD = Path(os.environ.get("IMUQ_SHARED", ROOT.parent / "shared")) / "data" / "broad-dev"
I32 = (-(2**31), 2**31 - 1)


def round_away(x: Fraction) -> int:
    """Nearest integer, ties away from zero."""
    n = abs(x)
    r = int(n + Fraction(1, 2))
    return r if x >= 0 else -r


def sat32(v: int) -> int:
    return max(I32[0], min(I32[1], v))


q16s = st.integers(-(2**31), 2**31 - 1)


@settings(max_examples=300, deadline=None)
@given(st.lists(q16s, min_size=3, max_size=3), st.lists(q16s, min_size=3, max_size=3),
       st.lists(st.integers(-4 * 65536, 4 * 65536), min_size=9, max_size=9),
       st.lists(st.integers(-32768, 32767), min_size=3, max_size=3),
       st.integers(1, 1000), st.integers(1, 1000))
def test_calibration_is_exact(m, off, mat, counts, num, den):
    """counts -> uT (x num / den) and M (m - offset), each rounded to nearest once and saturated."""
    L = heading._c()
    # unit conversion
    out = heading.mag_counts_to_ut(np.array([counts], np.int16), (num, den), None, "q16")[0]
    for c, o in zip(counts, out):
        assert o == sat32(round_away(Fraction(c * num * 65536, den)))
    # calibration: through the batch helper with counts = 0 would lose m, so use the C entry via MagCal rows
    cal = heading.MagCalQ16()
    for i in range(3):
        cal.offset[i] = off[i]
    for i in range(9):
        cal.matrix[i] = mat[i]
    fn = L.imuq_magcal_apply_q16
    import ctypes
    from imuq._native.ahrs import Vec3Q16
    fn.argtypes = [ctypes.POINTER(heading.MagCalQ16), Vec3Q16]
    fn.restype = Vec3Q16
    r = fn(ctypes.byref(cal), Vec3Q16(*m))
    d = [sat32(m[i] - off[i]) for i in range(3)]
    for i, got in enumerate((r.x, r.y, r.z)):
        exact = Fraction(sum(mat[3 * i + j] * d[j] for j in range(3)), 65536)
        assert got == sat32(round_away(exact))


def turning_body(seconds: float = 60.0, rate: int = 200, disturb=None):
    """A body turning about up at 30 deg/s from heading 70 deg, rolling +-20 deg, in a 48 uT field of dip 65 deg:
    (gyro rad/s, accel m/s^2, mag uT, dt us, truth body->ENU w,x,y,z)."""
    n = int(seconds * rate)
    t = np.arange(n + 1) / rate
    rot = (R.from_euler("z", np.radians(70 + 30 * t)[:, None]) *
           R.from_euler("x", np.radians(20) * np.sin(2 * np.pi * 0.08 * t)[:, None]))
    gyro = (rot[:-1].inv() * rot[1:]).as_rotvec() * rate
    body = rot[1:]
    accel = body.inv().apply([0, 0, 9.80665])
    me = [0, 48 * np.cos(np.radians(65)), -48 * np.sin(np.radians(65))]
    mag = body.inv().apply(me)
    if disturb is not None:
        mag = disturb(t[1:], mag)
    dt = np.full(n, 1_000_000 // rate, np.int64)
    dt[0] = 0
    return gyro, accel, mag, dt, body.as_quat()[:, [3, 0, 1, 2]]


def heading_error_deg(q: np.ndarray, truth: np.ndarray) -> np.ndarray:
    e = R.from_quat(q[:, [1, 2, 3, 0]]) * R.from_quat(truth[:, [1, 2, 3, 0]]).inv()
    return np.degrees(e.as_euler("ZYX")[:, 0])


@pytest.mark.parametrize("arith", ["q16", "f32"])
def test_finds_north_and_holds_through_bad_rows(arith):
    def disturb(t, m):
        m = m.copy()
        m[(t > 30) & (t < 35)] = np.nan                 # unusable rows
        m[(t > 40) & (t < 50)] *= 10                    # ten times the field
        return m
    g, a, m, dt, truth = turning_body(70.0, disturb=disturb)
    q, _, hf = heading.Filter9(arith).run_si(g, a, dt, m)
    q = q / (65536.0 if arith == "q16" else 1.0)
    err = heading_error_deg(q, truth)
    t = np.arange(len(dt)) / 200
    assert np.all(np.isfinite(q))
    assert np.abs(err[(t > 20) & (t < 30)]).max() < 0.5    # north found from a 70 deg start
    assert np.all(hf[(t > 30.05) & (t < 34.95)] & heading.FLAG["REJECTED"])
    assert np.mean((hf[(t > 41) & (t < 50)] & heading.FLAG["DISTURBED"]) > 0) > 0.95
    assert np.abs(err[(t > 30) & (t < 60)]).max() < 0.5    # held by the gyro meanwhile
    assert not (hf[(t > 60)] & heading.FLAG["DISTURBED"]).any()  # back within 10 s of the field's return


@pytest.mark.parametrize("arith", ["q16", "f32"])
def test_without_magnetometer_rows_the_6axis_filter(arith):
    g, a, m, dt, _ = turning_body(10.0)
    q9, fl9, hf = heading.Filter9(arith).run_si(g, a, dt, m, np.zeros(len(dt), bool))
    q6, fl6 = ahrs.Filter(arith).run_si(g, a, dt)
    assert np.array_equal(q9, q6) and np.array_equal(fl9, fl6)
    assert not hf.any()


def _broad_trial(name: str):
    sys.path.insert(0, str(ROOT / "bench"))
    import broad9
    import broad
    tr = broad.load(name, BROAD)
    mag = broad9.load_mag(name, BROAD)
    return tr, mag, broad9


@pytest.mark.skipif(not BROAD.is_dir(), reason=f"no BROAD development data at {BROAD}")
@pytest.mark.parametrize("name, at_most, vqf9", [
    ("32_disturbed_attached_magnet_1cm", 2.5, 7.67),       # measured 2.21 deg total
    ("28_disturbed_stationary_magnet_A", 3.0, 4.04),        # measured 2.66
])
def test_broad_regression(name, at_most, vqf9):
    """Real data, 9-axis Q16, no heading alignment: the magnetically disturbed trials stay at their figures
    (VQF 9D's own figures beside them, from the data README)."""
    tr, mag, broad9 = _broad_trial(name)
    q, _, hf = heading.Filter9("q16").run_si(tr.gyro, tr.accel, tr.dt_us, mag)
    total, head, incl = broad9.score9(q / 65536.0, tr.truth.q, tr.truth.scored)
    assert total <= at_most < vqf9
    assert (hf & heading.FLAG["DISTURBED"]).any()   # the disturbance is seen
