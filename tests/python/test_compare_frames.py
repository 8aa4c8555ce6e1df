"""Frame conversions of the filter comparison (bench/competitors.py), against hand-computed cases; and, when the
bench extra (imufusion, ahrs) is installed, each competitor's converted attitude on a known static tilt and a
slow rotation."""
from __future__ import annotations

import math
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from conftest import ROOT
from imuq import eval as ev
from imuq import rotation as rot
from imuq import sim

sys.path.insert(0, str(ROOT / "bench"))
import competitors as C  # noqa: E402

S = math.sqrt(0.5)
X, Y, Z = np.eye(3)


def same_rotation(a: np.ndarray, b: np.ndarray, tol: float = 1e-12) -> bool:
    return bool(np.allclose(a, b, atol=tol) or np.allclose(a, -b, atol=tol))


def test_nwu_identity_is_body_x_north_in_enu() -> None:
    # a device level with x north, y west, z up is the identity in NWU; in ENU its x is (0,1,0), y is (-1,0,0)
    q = C.nwu_to_enu([1.0, 0.0, 0.0, 0.0])
    assert same_rotation(q, np.array([S, 0.0, 0.0, S]))
    assert np.allclose(rot.rotate(q, X), Y)
    assert np.allclose(rot.rotate(q, Y), -X)
    assert np.allclose(rot.rotate(q, Z), Z)


def test_ned_identity_is_body_x_north_y_east_z_down_in_enu() -> None:
    q = C.ned_to_enu([1.0, 0.0, 0.0, 0.0])
    assert same_rotation(q, np.array([0.0, S, S, 0.0]))
    assert np.allclose(rot.rotate(q, X), Y)   # north
    assert np.allclose(rot.rotate(q, Y), X)   # east
    assert np.allclose(rot.rotate(q, Z), -Z)  # down


def test_nwu_roll_about_north_by_hand() -> None:
    # +30 deg roll about body x pointing north, in NWU: q = (cos 15, sin 15, 0, 0); body z goes to
    # NWU (0, -sin 30, cos 30), i.e. half a unit towards east: ENU (sin 30, 0, cos 30); body x stays north.
    q = C.nwu_to_enu([math.cos(math.radians(15)), math.sin(math.radians(15)), 0.0, 0.0])
    c, s = math.cos(math.radians(30)), math.sin(math.radians(30))
    assert np.allclose(rot.rotate(q, X), [0.0, 1.0, 0.0])
    assert np.allclose(rot.rotate(q, Z), [s, 0.0, c])


@settings(max_examples=200)
@given(st.lists(st.floats(-1, 1), min_size=4, max_size=4).filter(lambda v: np.linalg.norm(v) > 0.1),
       st.sampled_from(["enu", "nwu", "ned"]))
def test_round_trip_and_gravity_direction(v: list, conv: str) -> None:
    q = rot.normalize(np.array(v))
    assert same_rotation(C.from_enu(C.to_enu(q, conv), conv), q, 1e-12)
    # the body-frame direction of earth "up" is what inclination sees: NWU/ENU share it, NED's up is -z
    up_body = rot.rotate_inv(C.to_enu(q, conv), Z)
    own_up = -Z if conv == "ned" else Z
    assert np.allclose(up_body, rot.rotate_inv(q, own_up), atol=1e-12)


@pytest.mark.parametrize("accel,expected", [
    ((0.0, 0.0, 9.8), (1.0, 0.0, 0.0, 0.0)),
    ((1.0, 0.0, 0.0), (S, 0.0, -S, 0.0)),   # body x up: -90 deg about y takes x to z
    ((0.0, 2.0, 0.0), (S, S, 0.0, 0.0)),    # body y up: +90 deg about x takes y to z
    ((0.0, 0.0, -1.0), (0.0, 1.0, 0.0, 0.0)),  # upside down: 180 deg about x
])
def test_accel_init_quat_by_hand(accel: tuple, expected: tuple) -> None:
    q = C.accel_init_quat(accel)
    assert same_rotation(q, np.array(expected))
    a = np.asarray(accel, float)
    assert np.allclose(rot.rotate(q, a / np.linalg.norm(a)), Z)


@settings(max_examples=200)
@given(st.lists(st.floats(-20, 20), min_size=3, max_size=3).filter(lambda v: np.linalg.norm(v) > 1e-3))
def test_accel_init_quat_maps_up_to_z_without_yaw(v: list) -> None:
    q = C.accel_init_quat(v)
    a = np.asarray(v) / np.linalg.norm(v)
    assert np.allclose(rot.rotate(q, a), Z, atol=1e-9)
    assert abs(q[3]) < 1e-12  # shortest arc to z: the rotation axis a x z is horizontal


def test_accel_init_quat_rejects_zero() -> None:
    with pytest.raises(ValueError):
        C.accel_init_quat((0.0, 0.0, 0.0))


def test_dt_and_units() -> None:
    assert np.array_equal(C.dt_seconds([5, 1005, 2006]), [0.0, 0.001, 0.001001])
    g, a = C.fusion_units(np.array([[math.pi, 0.0, -math.pi / 2]]), np.array([[0.0, 0.0, sim.G]]))
    assert np.allclose(g, [[180.0, 0.0, -90.0]]) and np.allclose(a, [[0.0, 0.0, 1.0]])


# ----------------------------------------------------------------------------------------------------------------
# With the competitor libraries (installed by `make bench`: pip install -e 'host[bench]')

COMPETITORS = [e for e in C.entries() if e.needs]


def _needs(e: C.Entry) -> None:
    for m in e.needs:
        pytest.importorskip(m)


@pytest.fixture(scope="module")
def tilt() -> sim.SimResult:
    # noise-free, 25 deg roll and -15 deg pitch: a wrong sense (earth->body) would show about twice the tilt
    return sim.simulate("static", 200, 3.0, seed=1, noise=False, roll_deg=25.0, pitch_deg=-15.0)


@pytest.mark.parametrize("entry", COMPETITORS, ids=[e.key for e in COMPETITORS])
def test_competitor_static_tilt_matches_truth(entry: C.Entry, tilt: sim.SimResult) -> None:
    _needs(entry)
    q = entry.run(tilt)
    incl = np.degrees(ev.inclination_error(q, tilt.truth_q))
    assert incl.max() < 1.0, f"{entry.label}: converted tilt off by up to {incl.max():.2f} deg"
    m = ev.evaluate(q, tilt.truth_q)
    assert m["total_max_deg"] < 1.0, f"{entry.label}: heading-aligned error up to {m['total_max_deg']:.2f} deg"


@pytest.mark.parametrize("entry", COMPETITORS, ids=[e.key for e in COMPETITORS])
def test_competitor_slow_rotation_is_sane(entry: C.Entry) -> None:
    # a rotating body checks the sense of the gyro integration too (q_dot = q (x) w / 2, body rates)
    _needs(entry)
    r = sim.simulate("slow", 200, 20.0, seed=1, noise=False)
    q = entry.run(r)
    k = int(3.5 * r.rate_hz)  # after Fusion's 3 s start-up, during which it holds heading at 0
    m = ev.evaluate(q[k:], r.truth_q[k:])
    assert m["inclination_rms_deg"] < 1.5, f"{entry.label}: inclination RMS {m['inclination_rms_deg']:.2f} deg"
    assert m["total_rms_deg"] < 2.0, f"{entry.label}: total RMS {m['total_rms_deg']:.2f} deg"


def test_fusion_conventions_agree_after_conversion(tilt: sim.SimResult) -> None:
    pytest.importorskip("imufusion")
    enu = C.run_fusion(tilt, convention="enu")
    nwu = C.run_fusion(tilt, convention="nwu")
    ned = C.run_fusion(tilt, convention="ned")
    # same inclination whatever the earth frame; NWU and NED share Fusion's heading zero (x north), ENU's is x east
    for q in (nwu, ned):
        d = np.degrees(ev.inclination_error(q, enu))
        assert d.max() < 0.01
    assert np.degrees(rot.angle_between(nwu, ned)).max() < 0.01
    # the constant yaw taking the x-north estimate onto the x-east one is -90 deg about up
    assert abs(ev.best_heading_offset(nwu, enu) + math.pi / 2) < math.radians(0.05)
