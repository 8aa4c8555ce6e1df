/* Gyro integration, integer path: exact constant-rate rotation per step on a Q2.30 quaternion with carried residues. */
#include "imuq/integrate_q16.h"
#include "fixed.h"

#define Q30_ONE ((int32_t)1 << 30)
#define Q28_ONE ((int32_t)1 << 28)

/* round(2^51 / 10^6): D = dt_us * 2^36 / 10^6 = dt_us * C / 2^15, so that h[Q30] = rate25 * D / 2^32. */
#define DT_SCALE 2251799814u
/* tan(a)/a = 1 + a^2 (1/3 + a^2 (2/15 + a^2 17/315)): the coefficients in Q30 (integer literals, as every
 * FX_C value here: exact where double has 32 bits too, AVR). */
#define TAN_C1 INT32_C(357913941) /* FX_C(1.0 / 3.0, 30) */
#define TAN_C2 INT32_C(143165577) /* FX_C(2.0 / 15.0, 30) */
#define TAN_C3 INT32_C(57947971) /* FX_C(17.0 / 315.0, 30) */

/* round(a b / 2^n) (fx_mulr), round(a b / 2^30): out of line on ARMv6-M and AVR (flash; the steps that use them
 * are the long ones, the renormalisations and the large turns, and the normalisation), inline elsewhere */
#if (defined(__ARM_ARCH_6M__) || defined(__AVR__)) && defined(__GNUC__)
#define MULR_FN static __attribute__((noinline))
#else
#define MULR_FN FX_INLINE
#endif
MULR_FN int32_t mulr30(int32_t a, int32_t b) { return fx_mulr(a, b, 30); }
MULR_FN int32_t mulr_n(int32_t a, int32_t b, unsigned n) { return fx_mulr(a, b, n); }
/* round(sum of v[i]^2 / 2^30) (fx_round64) for a result in int32 range */
MULR_FN int32_t sumsq_q30(const int32_t *v, int n)
{
    int64_t acc = 0;
    int i;
    for (i = 0; i < n; i++) acc += fx_smul64(v[i], v[i]);
    return fx_round64(acc, 30);
}


void imuq_fx_normalize4(int32_t q[4])
{
    uint32_t mag[4], m = 0;
    int neg[4], i, k, shift = 0;
    for (i = 0; i < 4; i++) {
        neg[i] = q[i] < 0;
        mag[i] = fx_uabs(q[i]);
        if (mag[i] > m) m = mag[i];
    }
    if (m == 0) {
        q[0] = Q30_ONE; q[1] = 0; q[2] = 0; q[3] = 0;
        return;
    }
    /* bring the largest magnitude into [2^29, 2^30) by a common shift (of magnitudes, never negative values) */
    while (m >= (UINT32_C(1) << 30)) { m >>= 1; shift--; }
    while (m < (UINT32_C(1) << 29)) { m <<= 1; shift++; }
    for (i = 0; i < 4; i++) mag[i] = shift >= 0 ? mag[i] << shift : mag[i] >> (-shift);
    {
        uint64_t n2 = 0;
        int32_t x, y;
        for (i = 0; i < 4; i++) n2 += fx_umul64(mag[i], mag[i]);
        x = (int32_t)(n2 >> 32); /* |q|^2 in Q28, in [0.25, 4) */
        /* 1/sqrt(x) by Newton from a seed chosen by range (x*y0^2 stays well inside (0, 3)) */
        if (x >= 2 * Q28_ONE) y = INT32_C(161061274); /* FX_C(0.6, 28) */
        else if (x >= Q28_ONE) y = INT32_C(228170138); /* FX_C(0.85, 28) */
        else if (x >= Q28_ONE / 2) y = INT32_C(322122547); /* FX_C(1.2, 28) */
        else y = INT32_C(456340275); /* FX_C(1.7, 28) */
        for (k = 0; k < 6; k++) {
            int32_t xy2 = mulr_n(mulr_n(x, y, 28), y, 28);
            y = mulr_n(y, 3 * Q28_ONE - xy2, 29);
        }
        for (i = 0; i < 4; i++) {
            int32_t v = mulr_n((int32_t)mag[i], y, 28);
            q[i] = neg[i] ? -v : v;
        }
    }
}

void imuq_integrate_init_q30_q16(imuq_integrate_q16_t *s, const int32_t q30[4])
{
    int i;
    for (i = 0; i < 4; i++) s->q[i] = q30[i];
    imuq_fx_normalize4(s->q);
    for (i = 0; i < 3; i++) s->res[i] = 0x80000000u;
    s->since = 0;
}

void imuq_integrate_init_q16(imuq_integrate_q16_t *s, imuq_quat_q16_t q0)
{
    int32_t q[4];
    q[0] = q0.w; q[1] = q0.x; q[2] = q0.y; q[3] = q0.z;
    imuq_integrate_init_q30_q16(s, q); /* the normalisation is scale-invariant: Q16 values serve as they are */
}

/* Exact signed 32x32 -> 64 product, always inline (the step's products; on ARMv6-M four 16x16 products, no
 * __aeabi_lmul and no call) */
FX_INLINE int64_t smul64_inline(int32_t a, int32_t b)
{
#if defined(__ARM_ARCH_6M__)
    uint32_t ua = fx_uabs(a), ub = fx_uabs(b);
    uint32_t al = ua & 0xFFFFu, ah = ua >> 16, bl = ub & 0xFFFFu, bh = ub >> 16;
    uint32_t ll = al * bl, lh = al * bh, hl = ah * bl, hh = ah * bh;
    uint32_t mid = lh + (ll >> 16), mid2 = (mid & 0xFFFFu) + hl;
    uint64_t m = ((uint64_t)(hh + (mid >> 16) + (mid2 >> 16)) << 32) | ((mid2 << 16) | (ll & 0xFFFFu));
    return (a < 0) != (b < 0) ? -(int64_t)m : (int64_t)m;
#else
    return (int64_t)a * b;
#endif
}

/* round((a0 b0 + a1 b1 + a2 b2) / 2^30) (fx_round64: ties away from zero) for a result in int32 range: out of line
 * on ARMv6-M (the three 16x16-product expansions once in flash, ~40 instructions per step more than inline),
 * inline elsewhere (one SMULL each) */
#if (defined(__ARM_ARCH_6M__) || defined(__AVR__)) && defined(__GNUC__)
static __attribute__((noinline)) int32_t dot3_q30(int32_t a0, int32_t b0, int32_t a1, int32_t b1, int32_t a2, int32_t b2)
#else
FX_INLINE int32_t dot3_q30(int32_t a0, int32_t b0, int32_t a1, int32_t b1, int32_t a2, int32_t b2)
#endif
{
    return fx_round64(smul64_inline(a0, b0) + smul64_inline(a1, b1) + smul64_inline(a2, b2), 30);
}

/* floor(v / 2^32) for any signed 64-bit v with the result in int32 range; no shift of a negative value. */
FX_INLINE int32_t floor_div32(int64_t v)
{
    if (v >= 0) return (int32_t)((uint64_t)v >> 32);
    return -(int32_t)(((uint64_t)(-(v + 1))) >> 32) - 1;
}

/* Half-angle increment of one axis: h = floor((rate*D + res) / 2^32) in Q30; the low 32 bits stay as residue
 * (res is biased by 2^31, which makes the floor a round-to-nearest). */
FX_INLINE int32_t half_angle(int32_t rate, int32_t d, uint32_t *res)
{
    int64_t v = smul64_inline(rate, d) + (int64_t)*res;
    *res = (uint32_t)((uint64_t)v & 0xFFFFFFFFu);
    return floor_div32(v);
}

static void step_once(imuq_integrate_q16_t *s, imuq_rate25_t rate, uint32_t dt_us)
{
    int32_t h[3], t[3], q[4], n2r, sc, f, d;
    uint32_t hmax;
    int i, j, big;
    d = (int32_t)((fx_umul64(dt_us, DT_SCALE) + (1u << 14)) >> 15); /* dt_us <= 10000: < 2^30 */
    h[0] = half_angle(rate.x, d, &s->res[0]);
    h[1] = half_angle(rate.y, d, &s->res[1]);
    h[2] = half_angle(rate.z, d, &s->res[2]);
    hmax = fx_uabs(h[0]);
    if (fx_uabs(h[1]) > hmax) hmax = fx_uabs(h[1]);
    if (fx_uabs(h[2]) > hmax) hmax = fx_uabs(h[2]);
    big = hmax >= (UINT32_C(1) << 19);
    n2r = 0;
    f = 0;
    if (hmax >= (UINT32_C(1) << 23)) { /* 2^-7 rad and more: tan by its series to h^6, in full precision */
        n2r = sumsq_q30(h, 3); /* |h|^2 */
        f = mulr30(n2r, TAN_C1 + mulr30(n2r, TAN_C2 + mulr30(n2r, TAN_C3)));
        for (i = 0; i < 3; i++) t[i] = h[i] + mulr30(h[i], f);
    } else if (big) {
        /* 2^-11 .. 2^-7 rad: f = |h|^2 / 3 (the h^4 and h^6 terms add < 0.1 LSB) from 16-bit products: h >> 15
         * (<= 2^8) squared, f < 2^15 (Q30); h f from h >> 8 (< 2^15) and f >> 1: Q22 x Q29 = Q51 -> Q30 */
        int32_t h15[3];
        for (i = 0; i < 3; i++) h15[i] = fx_round32(h[i], 15);
        n2r = h15[0] * h15[0] + h15[1] * h15[1] + h15[2] * h15[2]; /* Q30 */
        f = (int32_t)fx_udiv3((uint32_t)(n2r + 1)); /* n2r >= 0: the unsigned quotient, the same */
        for (i = 0; i < 3; i++) t[i] = h[i] + fx_round32(fx_round32(h[i], 8) * fx_round32(f, 1), 21);
    } else {
        for (i = 0; i < 3; i++) t[i] = h[i];
    }
    /* q (x) (1, t) = q + q (x) (0, t); every component rounded once (|t| < 2^29: -t is exact) */
    {
        int32_t w = s->q[0], x = s->q[1], y = s->q[2], z = s->q[3];
        q[0] = w - dot3_q30(x, t[0], y, t[1], z, t[2]);
        q[1] = x + dot3_q30(w, t[0], y, t[2], z, -t[1]);
        q[2] = y + dot3_q30(w, t[1], x, -t[2], z, t[0]);
        q[3] = z + dot3_q30(w, t[2], x, t[1], y, -t[0]);
    }
    /* length: the step multiplies |q|^2 by exactly 1 + |t|^2, undone by q (1 + u)^(-1/2) = q - q (u/2 - 3u^2/8)
     * (u = |t|^2 ~ |h|^2 (1 + 2f), to O(u^3); the correction from the Q15 quaternion and its factor in Q24:
     * 16x16 products); every 16th step (and after a long sub-step) the Newton renormalisation s = (3 - |q|^2)
     * / 2, repeated while |q|^2 is far from 1 (one pass leaves an error of 3/8 (|q|^2 - 1)^2), clears the
     * rounding's drift */
    if (++s->since >= 16u || hmax >= (UINT32_C(1) << 25)) {
        s->since = 0;
        for (i = 0; i < 4; i++) {
            n2r = sumsq_q30(q, 4);
            sc = (int32_t)((3u * (uint32_t)Q30_ONE - (uint32_t)n2r) >> 1);
            for (j = 0; j < 4; j++) q[j] = mulr30(q[j], sc);
            if (n2r - Q30_ONE < (INT32_C(1) << 16) && Q30_ONE - n2r < (INT32_C(1) << 16)) break;
        }
    } else if (big) {
        int32_t u = n2r + 2 * fx_mulr(n2r, f, 30);
        int32_t dl = fx_round32(fx_round32(u, 1) - fx_mulr(fx_mulr(u, u, 30), 3 * (Q30_ONE / 8), 30), 6);
        for (j = 0; j < 4; j++) q[j] -= fx_round32(fx_round32(q[j], 15) * dl, 9);
    }
    for (i = 0; i < 4; i++) s->q[i] = q[i];
}

uint32_t imuq_integrate_step_q16(imuq_integrate_q16_t *s, imuq_rate25_t rate, uint32_t dt_us)
{
    uint32_t left;
    if (dt_us > IMUQ_INTEGRATE_Q16_MAX_DT_US) dt_us = IMUQ_INTEGRATE_Q16_MAX_DT_US;
    left = dt_us;
    while (left > IMUQ_INTEGRATE_Q16_MAX_STEP_US) {
        step_once(s, rate, IMUQ_INTEGRATE_Q16_MAX_STEP_US);
        left -= IMUQ_INTEGRATE_Q16_MAX_STEP_US;
    }
    if (left > 0) step_once(s, rate, left);
    return dt_us;
}

imuq_quat_q16_t imuq_integrate_get_q16(const imuq_integrate_q16_t *s)
{
    imuq_quat_q16_t q;
    q.w = fx_round32(s->q[0], 14);
    q.x = fx_round32(s->q[1], 14);
    q.y = fx_round32(s->q[2], 14);
    q.z = fx_round32(s->q[3], 14);
    return q;
}

void imuq_integrate_get_q30_q16(const imuq_integrate_q16_t *s, int32_t q30[4])
{
    int i;
    for (i = 0; i < 4; i++) q30[i] = s->q[i];
}

size_t imuq_integrate_run_q16(imuq_integrate_q16_t *s, const int32_t *rate25, const uint32_t *dt_us, size_t n,
                         int32_t *out_q16)
{
    size_t i;
    for (i = 0; i < n; i++) {
        imuq_rate25_t r;
        r.x = rate25[3 * i]; r.y = rate25[3 * i + 1]; r.z = rate25[3 * i + 2];
        imuq_integrate_step_q16(s, r, dt_us[i]);
        if (out_q16 != NULL) {
            imuq_quat_q16_t q = imuq_integrate_get_q16(s);
            out_q16[4 * i] = q.w; out_q16[4 * i + 1] = q.x; out_q16[4 * i + 2] = q.y; out_q16[4 * i + 3] = q.z;
        }
    }
    return n;
}

size_t imuq_integrate_state_size_q16(void) { return sizeof(imuq_integrate_q16_t); }
