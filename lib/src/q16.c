/* Q16.16 fixed-point scalar arithmetic: conversions, rounded and saturating mul/div, sqrt and trigonometry. */
#include "imuq/q16.h"

#include "q16_internal.h"
#include "fixed.h"

typedef union { float f; uint32_t u; } f32_bits_t;

imuq_q16_t imuq_f32_to_q16(float f)
{
    f32_bits_t b;
    b.f = f;
    const uint32_t neg = b.u >> 31;
    const uint32_t e = (b.u >> 23) & 0xFFu;
    const uint32_t frac = b.u & 0x7FFFFFu;
    if (e == 0xFFu) {
        if (frac != 0) return 0;                  /* NaN */
        return neg ? IMUQ_Q16_MIN : IMUQ_Q16_MAX;           /* +-Inf */
    }
    if (e == 0) return 0;                         /* zero or subnormal (< 2^-126): rounds to 0 */
    const uint64_t mant = (uint64_t)(frac | 0x800000u);
    /* value = mant * 2^(e - 150); raw = value * 2^16 = mant * 2^(e - 134) */
    uint64_t mag;
    if (e >= 134u) {
        const uint32_t sh = e - 134u;
        if (sh > 8u) return neg ? IMUQ_Q16_MIN : IMUQ_Q16_MAX;
        mag = mant << sh;                         /* < 2^32 */
    } else {
        const uint32_t sh = 134u - e;
        mag = sh >= 40u ? 0u : fx_urshift64(mant, (unsigned)sh); /* ties away from zero (on the magnitude) */
    }
    return fx_sat32(neg ? -(int64_t)mag : (int64_t)mag);
}

float imuq_q16_to_f32(imuq_q16_t a)
{
    f32_bits_t b;
    if (a == 0) return 0.0f;
    const uint32_t neg = a < 0 ? 1u : 0u;
    uint32_t m = fx_uabs(a);
    unsigned p = 31;                              /* position of the most significant bit */
    while ((m >> p) == 0) p--;
    uint32_t mant;
    if (p <= 23u) {
        mant = m << (23u - p);
    } else {
        const unsigned n = p - 23u;               /* round to nearest, ties to even */
        const uint32_t rem = m & ((1u << n) - 1u), half = 1u << (n - 1u);
        mant = m >> n;
        if (rem > half || (rem == half && (mant & 1u))) mant++;
        if (mant == (UINT32_C(1) << 24)) { mant >>= 1; p++; }
    }
    const uint32_t e = (uint32_t)p + 127u - 16u;
    b.u = (neg << 31) | (e << 23) | (mant & 0x7FFFFFu);
    return b.f;
}

imuq_q16_t imuq_int_to_q16(int32_t i)
{
    if (i > 32767) return IMUQ_Q16_MAX;
    if (i < -32768) return IMUQ_Q16_MIN;
    return (imuq_q16_t)(i * 65536);
}

imuq_q16_t imuq_add_q16(imuq_q16_t a, imuq_q16_t b) { return fx_sat32((int64_t)a + b); }
imuq_q16_t imuq_sub_q16(imuq_q16_t a, imuq_q16_t b) { return fx_sat32((int64_t)a - b); }
imuq_q16_t imuq_neg_q16(imuq_q16_t a) { return fx_sat32(-(int64_t)a); }
imuq_q16_t imuq_abs_q16(imuq_q16_t a) { return fx_sat32((int64_t)fx_uabs(a)); }

imuq_q16_t imuq_mul_q16(imuq_q16_t a, imuq_q16_t b) { return fx_sat32(fx_rshift64(fx_smul64(a, b), 16)); }

imuq_q16_t imuq_div_q16(imuq_q16_t a, imuq_q16_t b)
{
    if (b == 0) return a > 0 ? IMUQ_Q16_MAX : (a < 0 ? IMUQ_Q16_MIN : 0);
    const uint64_t ua = (uint64_t)fx_uabs(a) << 16, ub = fx_uabs(b);
    uint64_t q = ua / ub;
    const uint64_t r = ua - q * ub;
    if (2u * r >= ub) q++;                        /* ties away from zero */
    return fx_sat32(((a < 0) != (b < 0)) ? -(int64_t)q : (int64_t)q);
}

imuq_q16_t imuq_sqrt_q16(imuq_q16_t a)
{
    if (a <= 0) return 0;
    return (imuq_q16_t)fx_isqrt64_round((uint64_t)(uint32_t)a << 16);
}

/* ---- trigonometry cores (Q30) ---- */

/* round(pi/2 * 2^46) */
#define HALF_PI_Q46 ((int64_t)110534964875444)
#define HALF_PI_Q30 ((int64_t)1686629713)
#define QUARTER_PI_Q30 ((int64_t)843314857)
#define PI_Q30 ((int64_t)3373259426)
#define TAN_PI_8_Q30 INT64_C(444758426) /* FX_C(0.41421356237309504880, 30): tan(pi/8) = sqrt 2 - 1 */


void imuq_sincos_q46(int64_t x, int64_t *s_out, int64_t *c_out)
{
    /* k = round(x / (pi/2)); r = x - k pi/2 in [-pi/4, pi/4] (46-bit constant: error < k * 2^-47 rad) */
    const uint64_t ax = fx_uabs64(x);
    uint64_t k = (ax + (uint64_t)HALF_PI_Q46 / 2u) / (uint64_t)HALF_PI_Q46;
    int64_t r = (int64_t)(ax - k * (uint64_t)HALF_PI_Q46);   /* exact in int64: |r| <= pi/4 * 2^46 */
    const int64_t r30 = fx_rshift64(r, 16);
    const int64_t t = fx_mul_q30(r30, r30);
    /* Taylor series to degree 11 (sin) / 12 (cos) on |r| <= pi/4: truncation < 1e-11 */
    int64_t s;
    {
        /* sin r = r (1 - t/6 (1 - t/20 (1 - t/42 (1 - t/72 (1 - t/110 (1 - t/156)))))); the coefficients as
         * FX_C(1.0 / n, 30) would give them, as integer literals (exact where double has 32 bits too, AVR) */
        static const int64_t inv_s[6] = {INT64_C(6882960), INT64_C(9761289), INT64_C(14913081),
                                         INT64_C(25565282), INT64_C(53687091), INT64_C(178956971)};
        /* cos r = 1 - t/2 (1 - t/12 (1 - t/30 (1 - t/56 (1 - t/90 (1 - t/132))))) */
        static const int64_t inv_c[6] = {INT64_C(8134408), INT64_C(11930465), INT64_C(19173961),
                                         INT64_C(35791394), INT64_C(89478485), INT64_C(536870912)};
        int64_t hs = IMUQ_Q30_ONE, hc = IMUQ_Q30_ONE;
        for (int i = 0; i < 6; i++) {
            hs = IMUQ_Q30_ONE - fx_mul_q30(fx_mul_q30(t, inv_s[i]), hs);
            hc = IMUQ_Q30_ONE - fx_mul_q30(fx_mul_q30(t, inv_c[i]), hc);
        }
        s = fx_mul_q30(r30, hs);
        int64_t c = hc;
        /* angle = sign(x) * (k pi/2 + r) */
        switch ((unsigned)(k & 3u)) {
        case 0: break;
        case 1: { int64_t tmp = s; s = c; c = -tmp; } break;
        case 2: s = -s; c = -c; break;
        default: { int64_t tmp = s; s = -c; c = tmp; } break;
        }
        if (x < 0) s = -s;
        *s_out = s;
        *c_out = c;
    }
}

int64_t imuq_atan_ratio_q30(uint64_t num, uint64_t den)
{
    if (num == 0) return 0;
    if (den == 0) return HALF_PI_Q30;
    int swapped = 0;
    if (num > den) { uint64_t tmp = num; num = den; den = tmp; swapped = 1; }
    int64_t t = (int64_t)(((num << 30) + den / 2u) / den);        /* t = num/den in [0, 1], Q30 */
    int64_t base = 0;
    if (t > TAN_PI_8_Q30) {                                           /* atan t = pi/4 + atan((t-1)/(t+1)) */
        const int64_t n = t - IMUQ_Q30_ONE, d = t + IMUQ_Q30_ONE;     /* n <= 0 */
        const uint64_t un = fx_uabs64(n);
        const int64_t u = (int64_t)(((un << 30) + (uint64_t)d / 2u) / (uint64_t)d);
        t = -u;
        base = QUARTER_PI_Q30;
    }
    /* |t| <= tan(pi/8): atan t = t (1 - s/3 + s^2/5 - ...), 11 terms: truncation < 2^-33 */
    static const int64_t coef[11] = {
        INT64_C(1073741824), INT64_C(-357913941), INT64_C(214748365), INT64_C(-153391689), INT64_C(119304647),
        INT64_C(-97612893), INT64_C(82595525), INT64_C(-71582788), INT64_C(63161284), INT64_C(-56512728),
        INT64_C(51130563)}; /* FX_C((-1)^k / (2k+1), 30) */
    const int64_t s2 = fx_mul_q30(t, t);
    int64_t h = coef[10];
    for (int i = 9; i >= 0; i--) h = coef[i] + fx_mul_q30(s2, h);
    int64_t a = base + fx_mul_q30(t, h);
    return swapped ? HALF_PI_Q30 - a : a;
}

int64_t imuq_atan2_q30(int64_t y, int64_t x)
{
    if (y == 0 && x >= 0) return 0;
    if (y == 0) return PI_Q30;
    const int64_t a = imuq_atan_ratio_q30(fx_uabs64(y), fx_uabs64(x));
    const int64_t quad = x < 0 ? PI_Q30 - a : a;
    return y < 0 ? -quad : quad;
}

imuq_q16_t imuq_sin_q16(imuq_q16_t a)
{
    int64_t s, c;
    imuq_sincos_q46((int64_t)a * ((int64_t)1 << 30), &s, &c);
    return fx_sat32(fx_rshift64(s, 14));
}

imuq_q16_t imuq_cos_q16(imuq_q16_t a)
{
    int64_t s, c;
    imuq_sincos_q46((int64_t)a * ((int64_t)1 << 30), &s, &c);
    return fx_sat32(fx_rshift64(c, 14));
}

imuq_q16_t imuq_atan2_q16(imuq_q16_t y, imuq_q16_t x) { return (imuq_q16_t)fx_rshift64(imuq_atan2_q30(y, x), 14); }

imuq_q16_t imuq_asin_q16(imuq_q16_t a)
{
    if (a >= IMUQ_Q16_ONE) return (imuq_q16_t)fx_rshift64(HALF_PI_Q30, 14);
    if (a <= -IMUQ_Q16_ONE) return (imuq_q16_t)-fx_rshift64(HALF_PI_Q30, 14);
    /* asin a = atan2(a, sqrt(1 - a^2)); 1 - a^2 = (1-|a|)(1+|a|) exactly in Q32, its root in Q24 */
    const uint64_t ua = fx_uabs(a);
    const uint64_t c2_q32 = (65536u - ua) * (65536u + ua);
    const uint64_t c_q24 = fx_isqrt64_round(c2_q32 << 16);
    const int64_t r = imuq_atan_ratio_q30(ua << 8, c_q24);
    return (imuq_q16_t)(a < 0 ? -fx_rshift64(r, 14) : fx_rshift64(r, 14));
}

/* the Hamilton product as a table (a loop, for flash where speed does not matter): p[i] = sum over k of sign a[ia] b[ib] */
const signed char imuq_qmul_table[4][4][3] = {{{0, 0, 1}, {1, 1, -1}, {2, 2, -1}, {3, 3, -1}},
                                                     {{0, 1, 1}, {1, 0, 1}, {2, 3, 1}, {3, 2, -1}},
                                                     {{0, 2, 1}, {1, 3, -1}, {2, 0, 1}, {3, 1, 1}},
                                                     {{0, 3, 1}, {1, 2, 1}, {2, 1, -1}, {3, 0, 1}}};

void imuq_qmul_i32(const int32_t a[4], const int32_t b[4], int32_t p[4])
{
    /* written out: as a loop over imuq_qmul_table it is smaller by a few bytes but ~3x the instructions */
    p[0] = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3];
    p[1] = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2];
    p[2] = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1];
    p[3] = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0];
}
