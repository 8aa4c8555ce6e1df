#!/usr/bin/env python3
"""Writes tests/vectors/golden.c: Q16 cases with results from exact arithmetic (fractions / float64), no C code.

Run: python3 tests/vectors/gen_golden.py [--check]   (--check: exit 1 if golden.c differs from what it would write)
"""
from __future__ import annotations

import math
import random
import struct
import sys
from fractions import Fraction
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "python"))
from exact import ONE, QMAX, QMIN, qconj, qdot, qmul, rotate, to_q16, val  # noqa: E402

OPS = ["G_Q16_MUL", "G_Q16_DIV", "G_Q16_SQRT", "G_Q16_ADD", "G_Q16_SUB", "G_Q16_FROM_INT", "G_Q16_FROM_FLOAT",
       "G_Q16_TO_FLOAT", "G_Q16_SIN", "G_Q16_COS", "G_Q16_ATAN2", "G_Q16_ASIN",
       "G_QUAT_MUL", "G_QUAT_DOT", "G_QUAT_NORM", "G_QUAT_SCALE", "G_QUAT_ROTATE", "G_QUAT_MATRIX",
       "G_QUAT_NORMALIZE", "G_QUAT_INVERSE", "G_QUAT_DIV", "G_QUAT_AXIS_ANGLE",
       "G_MAG_COUNTS_TO_UT", "G_MAGCAL_APPLY"]
EXTREMES = [0, 1, -1, QMAX, QMIN, ONE, -ONE, ONE // 2, -(ONE // 2), 3, -3, 0x12345678, -0x12345678]


def f32_bits(x: float) -> int:
    return struct.unpack("<i", struct.pack("<f", x))[0]


def bits_f32(i: int) -> float:
    return struct.unpack("<f", struct.pack("<i", i))[0]


def nearest(x: float) -> int:
    return to_q16(Fraction(x))


def generate(seed: int = 20261213):
    rng = random.Random(seed)
    cases = []  # (op, tol, inputs, outputs)

    def add(op, tol, ins, outs):
        cases.append((op, tol, list(ins) + [0] * (8 - len(ins)), list(outs)))

    def rq(scale=ONE):
        return rng.randint(-scale, scale)

    pairs = [(a, b) for a in EXTREMES[:7] for b in EXTREMES[:7]] + \
            [(rng.randint(QMIN, QMAX), rng.randint(QMIN, QMAX)) for _ in range(40)] + \
            [(rq(4 * ONE), rq(4 * ONE)) for _ in range(40)]
    for a, b in pairs:
        add("G_Q16_MUL", 0, (a, b), [to_q16(val(a) * val(b))])
        add("G_Q16_DIV", 0, (a, b), [(QMAX if a > 0 else QMIN if a < 0 else 0) if b == 0 else to_q16(Fraction(a, b))])
        add("G_Q16_ADD", 0, (a, b), [max(QMIN, min(QMAX, a + b))])
        add("G_Q16_SUB", 0, (a, b), [max(QMIN, min(QMAX, a - b))])
    for a in EXTREMES + [rng.randint(0, QMAX) for _ in range(30)]:
        n = a << 16
        s = math.isqrt(n) if a > 0 else 0
        add("G_Q16_SQRT", 0, (a,), [0 if a <= 0 else (s + 1 if n - s * s > s else s)])
        add("G_Q16_TO_FLOAT", 0, (a,), [f32_bits(float(struct.unpack("<f", struct.pack("<f", a / ONE))[0]))])
    for i in [0, 1, -1, 32767, -32768, 32768, -32769, 2**31 - 1, -(2**31)] + [rng.randint(-40000, 40000) for _ in range(10)]:
        add("G_Q16_FROM_INT", 0, (i,), [max(QMIN, min(QMAX, i * ONE))])
    for f in [0.0, -0.0, 1.5, -1.5, 2.0**-17, -(2.0**-17), 3 * 2.0**-17, 32767.99, -32768.0, 1e30, -1e30,
              float("inf"), float("-inf"), float("nan"), 1e-40] + [rng.uniform(-40000, 40000) for _ in range(20)]:
        b = f32_bits(f)
        x = bits_f32(b)
        if math.isnan(x):
            r = 0
        elif math.isinf(x):
            r = QMAX if x > 0 else QMIN
        else:
            r = to_q16(Fraction(x))
        add("G_Q16_FROM_FLOAT", 0, (b,), [r])
    two_pi = int(2 * math.pi * ONE)
    for a in [0, 1, -1, two_pi, -two_pi, int(math.pi * ONE), ONE] + [rng.randint(-two_pi, two_pi) for _ in range(40)]:
        add("G_Q16_SIN", 4, (a,), [nearest(math.sin(a / ONE))])
        add("G_Q16_COS", 4, (a,), [nearest(math.cos(a / ONE))])
    for y, x in [(0, 0), (0, -ONE), (0, ONE), (ONE, 0), (-ONE, 0), (QMIN, QMIN), (QMAX, 1)] + \
            [(rng.randint(QMIN, QMAX), rng.randint(QMIN, QMAX)) for _ in range(30)]:
        add("G_Q16_ATAN2", 4, (y, x), [nearest(math.atan2(y, x) if (x or y) else 0.0)])
    for a in [ONE, -ONE, ONE - 1, -(ONE - 1), 0, ONE // 2] + [rng.randint(-ONE, ONE) for _ in range(30)]:
        add("G_Q16_ASIN", 4, (a,), [nearest(math.asin(a / ONE))])

    quats = [tuple(rq() for _ in range(4)) for _ in range(40)]
    quats += [(ONE, 0, 0, 0), (0, ONE, 0, 0), (0, 0, ONE, 0), (0, 0, 0, ONE), (0, 0, 0, 0)]
    for i, p in enumerate(quats):
        q = quats[(i * 7 + 3) % len(quats)]
        fp, fq_ = tuple(map(val, p)), tuple(map(val, q))
        add("G_QUAT_MUL", 0, p + q, [to_q16(c) for c in qmul(fp, fq_)])
        add("G_QUAT_DOT", 0, p + q, [to_q16(qdot(fp, fq_))])
        n2 = sum(c * c for c in p)
        s = math.isqrt(n2)
        add("G_QUAT_NORM", 0, p, [s + 1 if n2 - s * s > s else s])
        add("G_QUAT_SCALE", 0, p + (q[0],), [to_q16(c * fq_[0]) for c in fp])
        add("G_QUAT_ROTATE", 0, p + q[:3], [to_q16(c) for c in rotate(fp, fq_[:3])])
        cols = [rotate(fp, e) for e in ((1, 0, 0), (0, 1, 0), (0, 0, 1))]
        add("G_QUAT_MATRIX", 0, p, [to_q16(cols[j][i]) for i in range(3) for j in range(3)])
        if n2 == 0:
            add("G_QUAT_NORMALIZE", 0, p, [ONE, 0, 0, 0])
            add("G_QUAT_INVERSE", 0, p, [0, 0, 0, 0])
        else:
            nrm = Fraction(math.sqrt(n2))  # float64 root: far below 1 LSB of error
            add("G_QUAT_NORMALIZE", 1, p, [to_q16(Fraction(c) / nrm) for c in p])
            add("G_QUAT_INVERSE", 1, p, [to_q16(c / qdot(fp, fp)) for c in qconj(fp)])
        qn2 = qdot(fq_, fq_)
        add("G_QUAT_DIV", 1, p + q,
            [0] * 4 if qn2 == 0 else [to_q16(c / qn2) for c in qmul(fp, qconj(fq_))])
    for _ in range(20):
        ax = [rng.gauss(0, 1) for _ in range(3)]
        n = math.sqrt(sum(c * c for c in ax))
        axis = [round(c / n * ONE) for c in ax]
        ang = rng.randint(-int(2 * math.pi * ONE), int(2 * math.pi * ONE))
        h = ang / ONE / 2
        add("G_QUAT_AXIS_ANGLE", 1, axis + [ang],
            [nearest(math.cos(h))] + [to_q16(Fraction(math.sin(h)) * val(c)) for c in axis])

    # the magnetometer (imuq/magcal.h): counts -> uT (counts x num / den, rounded once), and the calibration
    # M (m - offset) (differences saturated, each row's sum exact, rounded once, saturated)
    def s32(v: int) -> int:
        return v - (1 << 32) if v >= 1 << 31 else v  # a uint32 as the int32 bits the case holds

    scales = [(1, 30), (1, 120), (3, 20), (1, 1), (0, 7), (5, 0), (2**32 - 1, 1), (1, 2**17), (7, 2**32 - 1),
              (1000, 3)]
    counts = [(0, 1, -1), (32767, -32768, 1500), (-32768, -32768, -32768), (12345, -678, 9)]
    for num, den in scales:
        for cnt in counts + [tuple(rng.randint(-32768, 32767) for _ in range(3)) for _ in range(3)]:
            add("G_MAG_COUNTS_TO_UT", 0, list(cnt) + [s32(num), s32(den)],
                [0 if den == 0 else to_q16(Fraction(c * num, den)) for c in cnt])

    def sat(v: int) -> int:
        return max(QMIN, min(QMAX, v))

    cal_cases = [((40 * ONE, -20 * ONE, 30 * ONE), (ONE, 0, 0), ONE, 0),
                 ((QMAX, QMIN, 0), (QMIN, QMAX, 0), QMAX, QMIN),
                 ((QMIN, QMAX, 1), (QMAX, QMIN, -1), QMAX, QMAX),
                 ((3, -3, 5), (0, 0, 0), ONE // 2, 1)]
    for _ in range(30):
        m = tuple(rng.randint(-100 * ONE, 100 * ONE) for _ in range(3))
        off = tuple(rng.randint(-60 * ONE, 60 * ONE) for _ in range(3))
        cal_cases.append((m, off, rng.randint(ONE // 2, 2 * ONE), rng.randint(-ONE // 8, ONE // 8)))
    for m, off, a_, b_ in cal_cases:
        nb = QMAX if b_ == QMIN else -b_
        mat = [[a_, b_, nb], [b_, a_, b_], [nb, b_, a_]]
        d = [sat(m[i] - off[i]) for i in range(3)]
        add("G_MAGCAL_APPLY", 0, list(m) + list(off) + [a_, b_],
            [to_q16(Fraction(sum(mat[r][j] * d[j] for j in range(3)), ONE * ONE)) for r in range(3)])
    return cases


def render(cases) -> str:
    lines = ["/* Generated by tests/vectors/gen_golden.py from exact arithmetic: do not edit. */",
             '#include "golden_runner.h"', "", "const golden_case_t golden_cases[] = {"]
    for op, tol, ins, outs in cases:
        o = outs + [0] * (9 - len(outs))
        lines.append(f"    {{{op}, {tol}, {len(outs)}, {{{', '.join(map(str, ins))}}}, {{{', '.join(map(str, o))}}}}},")
    lines += ["};", f"const unsigned golden_case_count = {len(cases)}u;", ""]
    return "\n".join(lines).replace("-2147483648", "(-2147483647 - 1)")


def main() -> int:
    text = render(generate())
    path = HERE / "golden.c"
    if "--check" in sys.argv:
        return 0 if path.exists() and path.read_text() == text else 1
    path.write_text(text)
    print(f"wrote {path.name}: {text.count(chr(10)) - 6} cases")
    return 0


if __name__ == "__main__":
    sys.exit(main())
