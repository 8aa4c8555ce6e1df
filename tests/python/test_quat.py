"""Quaternion ops (Q16 and float) through libimuq against exact arithmetic and numpy float64."""
from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import example, given, strategies as st

from exact import ONE, qconj, qdot, qmul, rotate, to_q16, val
from imuq._native.quat import call

comp = st.integers(-ONE, ONE)                          # |q| <= 2 for four components
quat = st.tuples(comp, comp, comp, comp)
vec = st.tuples(comp, comp, comp)
big = st.integers(-(2**31), 2**31 - 1)
bigquat = st.tuples(big, big, big, big)


def fq(q):
    return tuple(val(c) for c in q)


def lsb(a, b) -> int:
    return max(abs(x - y) for x, y in zip(a, b))


def rounded(xs):
    return tuple(to_q16(x) for x in xs)


# ---------------- seed facts, both paths ----------------
I, J, K, ONEQ = (0, 1, 0, 0), (0, 0, 1, 0), (0, 0, 0, 1), (1, 0, 0, 0)
FACTS = [(I, I, (-1, 0, 0, 0)), (J, J, (-1, 0, 0, 0)), (K, K, (-1, 0, 0, 0)),
         (I, J, K), (J, K, I), (K, I, J), (J, I, (0, 0, 0, -1)), (K, J, (0, -1, 0, 0)), (I, K, (0, 0, -1, 0)),
         ((1, 1, 0, 0), (2, 0, 1, 0), (2, 2, 1, 1)), ((2, 0, 1, 0), (1, 1, 0, 0), (2, 2, 1, -1))]


@pytest.mark.parametrize("a,b,expect", FACTS)
def test_seed_facts(a, b, expect) -> None:
    assert call("imuq_quat_mul_q16", tuple(c * ONE for c in a), tuple(c * ONE for c in b)) == tuple(c * ONE for c in expect)
    assert call("imuq_quat_mul_f32", a, b) == tuple(float(c) for c in expect)


def test_ijk_is_minus_one() -> None:
    ij = call("imuq_quat_mul_q16", tuple(c * ONE for c in I), tuple(c * ONE for c in J))
    assert call("imuq_quat_mul_q16", ij, tuple(c * ONE for c in K)) == (-ONE, 0, 0, 0)
    assert call("imuq_quat_mul_f32", call("imuq_quat_mul_f32", I, J), K) == (-1.0, 0.0, 0.0, 0.0)


# ---------------- Q16: exact results ----------------
@given(quat, quat)
def test_mul_q16_exact(a, b) -> None:
    assert call("imuq_quat_mul_q16", a, b) == rounded(qmul(fq(a), fq(b)))


@given(bigquat, bigquat)
def test_mul_q16_large_inputs_never_wrap(a, b) -> None:
    exact = qmul(fq(a), fq(b))
    got = call("imuq_quat_mul_q16", a, b)
    assert lsb(got, rounded(exact)) <= 1          # saturated where exact is out of range


@given(quat, quat)
def test_add_sub_dot_q16(a, b) -> None:
    assert call("imuq_quat_add_q16", a, b) == tuple(x + y for x, y in zip(a, b))
    assert call("imuq_quat_sub_q16", a, b) == tuple(x - y for x, y in zip(a, b))
    assert call("imuq_quat_dot_q16", a, b) == to_q16(qdot(fq(a), fq(b)))
    assert call("imuq_quat_neg_q16", a) == tuple(-x for x in a)
    assert call("imuq_quat_conj_q16", a) == (a[0], -a[1], -a[2], -a[3])


@given(quat, comp)
def test_scale_equals_mul_by_scalar_quat(q, s) -> None:
    assert call("imuq_quat_scale_q16", q, s) == rounded(c * val(s) for c in fq(q))
    assert lsb(call("imuq_quat_scale_q16", q, s), call("imuq_quat_mul_q16", q, (s, 0, 0, 0))) <= 0


@given(quat)
def test_norm_q16_correctly_rounded(q) -> None:
    n2 = sum(c * c for c in q)
    s = math.isqrt(n2)
    assert call("imuq_quat_norm_q16", q) == (s + 1 if n2 - s * s > s else s)


@given(quat)
def test_normalize_q16(q) -> None:
    if q == (0, 0, 0, 0):
        assert call("imuq_quat_normalize_q16", q) == (ONE, 0, 0, 0)
        return
    got = call("imuq_quat_normalize_q16", q)
    n = math.sqrt(sum(float(c) ** 2 for c in q))
    exact = tuple(Fraction(c) / Fraction(n) for c in q)
    assert lsb(got, rounded(exact)) <= 1
    length = math.sqrt(sum((c / ONE) ** 2 for c in got))
    assert abs(length - 1) <= 2**-15


@given(quat)
def test_inverse_q16(q) -> None:
    n2 = qdot(fq(q), fq(q))
    if n2 == 0:
        assert call("imuq_quat_inverse_q16", q) == (0, 0, 0, 0)
        return
    exact = tuple(c / n2 for c in qconj(fq(q)))   # (a, -v) / (a^2 + |v|^2)
    got = call("imuq_quat_inverse_q16", q)
    assert lsb(got, rounded(exact)) <= 1


@given(quat.filter(lambda q: sum(c * c for c in q) >= (ONE // 4) ** 2))
def test_q_times_inverse_is_one(q) -> None:
    # |q| >= 1/4 keeps the inverse (length <= 4) inside what the 2-LSB bound covers
    inv = call("imuq_quat_inverse_q16", q)
    for prod in (call("imuq_quat_mul_q16", q, inv), call("imuq_quat_mul_q16", inv, q)):
        assert lsb(prod, (ONE, 0, 0, 0)) <= 2 + 4 * max(1, int(4 * ONE / max(1, math.isqrt(sum(c * c for c in q)))))


@given(quat, quat)
def test_div_q16(a, b) -> None:
    n2 = qdot(fq(b), fq(b))
    got = call("imuq_quat_div_q16", a, b)
    if n2 == 0:
        assert got == (0, 0, 0, 0)
        return
    exact = tuple(c / n2 for c in qmul(fq(a), qconj(fq(b))))   # a b^-1
    assert lsb(got, rounded(exact)) <= 1


@given(quat, vec)
def test_rotate_q16_exact(q, v) -> None:
    assert call("imuq_quat_rotate_q16", q, v) == rounded(rotate(fq(q), fq(v)))


@given(quat)
def test_matrix_is_matrix_of_rotate(q) -> None:
    m = call("imuq_quat_to_matrix_q16", q)
    fqq = fq(q)
    cols = [rotate(fqq, e) for e in ((1, 0, 0), (0, 1, 0), (0, 0, 1))]
    exact = [cols[j][i] for i in range(3) for j in range(3)]       # row-major
    assert m == rounded(exact)


unit_f = st.tuples(*[st.floats(-1, 1)] * 4).filter(lambda q: sum(c * c for c in q) > 1e-3)


def unit(q):
    n = math.sqrt(sum(c * c for c in q))
    return tuple(c / n for c in q)


@given(unit_f)
def test_euler_roundtrip_q16(qf) -> None:
    q = unit(qf)
    e = call("imuq_quat_to_euler_q16", tuple(int(round(c * ONE)) for c in q))
    back = call("imuq_quat_from_euler_q16", e)
    b = np.array(back) / ONE
    d = abs(float(np.dot(b / np.linalg.norm(b), q)))
    # same rotation; inside the gimbal-lock band (cos pitch < 2^-12) roll is folded into yaw: up to ~0.03 deg
    assert math.degrees(2 * math.acos(min(1.0, d))) < 0.03


@pytest.mark.parametrize("path", ["q16", "f32"])
@pytest.mark.parametrize("pitch_deg", [90.0, -90.0])
def test_gimbal_lock_no_nan(path, pitch_deg) -> None:
    for yaw in (0.0, 0.7, -2.5):
        for roll in (0.0, 0.3):
            e = (roll, math.radians(pitch_deg), yaw)
            if path == "q16":
                q = call("imuq_quat_from_euler_q16", tuple(int(round(c * ONE)) for c in e))
                got = tuple(c / ONE for c in call("imuq_quat_to_euler_q16", q))
                back = np.array(call("imuq_quat_from_euler_q16", call("imuq_quat_to_euler_q16", q))) / ONE
                qq = np.array(q) / ONE
            else:
                q = call("imuq_quat_from_euler_f32", e)
                got = call("imuq_quat_to_euler_f32", q)
                back = np.array(call("imuq_quat_from_euler_f32", got))
                qq = np.array(q)
            assert all(math.isfinite(c) for c in got)
            assert abs(got[1] - math.radians(pitch_deg)) < 1e-3
            assert abs(abs(float(np.dot(back, qq))) - 1) < 2e-5  # same rotation


@given(vec, st.integers(-int(2 * math.pi * ONE), int(2 * math.pi * ONE)))
def test_axis_angle_q16(axis_raw, ang) -> None:
    a = np.array(axis_raw, float)
    if np.linalg.norm(a) < 100:
        return
    axis = tuple(int(round(c)) for c in a / np.linalg.norm(a) * ONE)
    got = call("imuq_quat_from_axis_angle_q16", axis, ang)
    h = ang / ONE / 2
    exact = (math.cos(h),) + tuple(math.sin(h) * c / ONE for c in axis)
    assert max(abs(g - e * ONE) for g, e in zip(got, exact)) <= 1


@given(unit_f, unit_f, st.integers(0, ONE))
@example((-1.0, 0.0, 0.0, 1.0), (-1.0, 0.0, 0.0, -1.0), 2)  # found by CI: 90 deg apart, the reference flipped b
def test_slerp_q16_matches_float64(af, bf, t) -> None:
    a, b = unit(af), unit(bf)
    qa = tuple(int(round(c * ONE)) for c in a)
    qb = tuple(int(round(c * ONE)) for c in b)
    got = np.array(call("imuq_quat_slerp_q16", qa, qb, t)) / ONE
    ref = slerp64(np.array(qa) / ONE, np.array(qb) / ONE, t / ONE)
    err = np.max(np.abs(got - ref))
    if sum(x * y for x, y in zip(qa, qb)) == 0:
        # a and b exactly 90 deg apart (dot 0 in integers): b and -b are equally short, and float64's dot of the
        # normalised pair (FMA) may land on either side of 0; either path is right
        for sb in (1, -1):
            alt = slerp64(np.array(qa) / ONE, sb * np.array(qb) / ONE, t / ONE, shortest=False)
            err = min(err, np.max(np.abs(got - alt)))
    assert err * ONE <= 4


def slerp64(a, b, t, shortest=True):
    a = a / np.linalg.norm(a)
    b = b / np.linalg.norm(b)
    d = float(np.dot(a, b))
    if d < 0 and shortest:
        b, d = -b, -d
    d = min(1.0, d)
    th = math.acos(d)
    if th < 1e-9:
        return a
    return (math.sin((1 - t) * th) * a + math.sin(t * th) * b) / math.sin(th)


# ---------------- float path vs float64 ----------------
fcomp = st.floats(-1, 1, width=32)
fquat = st.tuples(fcomp, fcomp, fcomp, fcomp)
fvec = st.tuples(fcomp, fcomp, fcomp)


def np_mul(a, b):
    return np.array([float(x) for x in qmul(tuple(map(Fraction, a)), tuple(map(Fraction, b)))])


@given(fquat, fquat)
def test_f32_mul_div_inverse(a, b) -> None:
    na, nb = np.linalg.norm(a), np.linalg.norm(b)
    tol = 1e-6 * max(1.0, na * nb)
    assert np.max(np.abs(np.array(call("imuq_quat_mul_f32", a, b)) - np_mul(a, b))) <= tol
    if nb > 0.1:
        inv = np.array(qconj(b), float) / nb**2
        assert np.max(np.abs(np.array(call("imuq_quat_inverse_f32", b)) - inv)) <= 1e-6 / nb
        ref = np_mul(a, tuple(inv))
        assert np.max(np.abs(np.array(call("imuq_quat_div_f32", a, b)) - ref)) <= 1e-6 * max(1.0, na / nb)
    if na > 0:
        n = np.array(call("imuq_quat_normalize_f32", a))
        assert np.max(np.abs(n - np.array(a) / na)) <= 1e-6


@given(fquat, fvec)
def test_f32_rotate(q, v) -> None:
    ref = np.array([float(c) for c in rotate(tuple(map(Fraction, q)), tuple(map(Fraction, v)))])
    tol = 1e-6 * max(1.0, np.linalg.norm(q) ** 2 * np.linalg.norm(v))
    assert np.max(np.abs(np.array(call("imuq_quat_rotate_f32", q, v)) - ref)) <= tol


@given(unit_f, unit_f, st.floats(0, 1))
def test_f32_slerp(af, bf, t) -> None:
    a, b = unit(af), unit(bf)
    a32 = np.array(a, np.float32).astype(float)
    b32 = np.array(b, np.float32).astype(float)
    got = np.array(call("imuq_quat_slerp_f32", tuple(a32), tuple(b32), t))
    err = np.max(np.abs(got - slerp64(a32, b32, np.float32(t))))
    # a . b so close to 0 that float32 cannot tell its sign (b and -b equally far: a 180 degree turn either way,
    # both arcs correct): the other arc is as right
    if abs(float(np.dot(a32, b32))) <= 4 * 2.0 ** -24 * float(np.sum(np.abs(a32 * b32))) + 2.0 ** -149:
        other = -b32 if np.dot(a32, b32) >= 0 else b32
        err = min(err, np.max(np.abs(got - slerp64(a32, other, np.float32(t), shortest=False))))
    assert err <= 2e-6


def test_zero_quaternion_both_paths() -> None:
    assert call("imuq_quat_normalize_f32", (0, 0, 0, 0)) == (1.0, 0.0, 0.0, 0.0)
    assert call("imuq_quat_inverse_f32", (0, 0, 0, 0)) == (0.0, 0.0, 0.0, 0.0)
    assert call("imuq_quat_inverse_q16", (0, 0, 0, 0)) == (0, 0, 0, 0)
    assert call("imuq_quat_normalize_q16", (0, 0, 0, 0)) == (ONE, 0, 0, 0)


def test_conversions() -> None:
    from imuq._native.quat import fn
    q = (0.5, -0.25, 1.0 / 3.0, -1e-6)
    assert call("imuq_quat_f32_to_q16", q) == tuple(fn("imuq_f32_to_q16")(c) for c in q)
    back = call("imuq_quat_q16_to_f32", call("imuq_quat_f32_to_q16", q))
    assert back == tuple(fn("imuq_q16_to_f32")(fn("imuq_f32_to_q16")(c)) for c in q)
