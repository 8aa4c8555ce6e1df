/* 6-axis attitude filter, integer path: the phases of ahrs_f32.c in fixed point (same steps, same formulas).
 *
 * Number formats (value = integer / 2^n, "Qn"):
 * - gyro: rate25 (rad/s Q25, sensor.h); accelerometer in g: Q16 at the input, Q25 inside (components of
 *   the input clamped to +-16 g: |a| <= 27.8 g, differences of two such vectors fit Q25's +-64 g);
 * - quaternions q_gyr, q_acc: Q30; rotation matrices: Q30 from the Q15-rounded quaternion (16x16 products; an
 *   entry is off by at most 2^-14); the estimator's regressor rows: Q14 (16x16 products);
 * - low-pass factors k = dt / tau (clamped to 1/2): Q31; mean squares: Q32 of (rad/s)^2 and g^2;
 * - the Kalman filter works in normalised units (bias / bias_sigma_init, scale / scale_sigma_init):
 *   covariance Q30, measurements Q20, each scalar measurement row scaled by a power of two so that its largest
 *   element is in [1/2, 1) (Q30), gain Q30; one 64/32 division per scalar measurement (every
 *   estimator_period_us, none per sample).
 * Rounding: every product is rounded to nearest (ties away from zero, fx_mulr/fx_round64) unless noted; stores
 * into int32 saturate where a value could exceed its format. No shift of a negative value anywhere. */
#include "imuq/ahrs_q16.h"
#include "imuq/quat_q16.h"
#include "ahrs_core.h"
#include "fixed.h"
#include "q16_internal.h"
#include "imuq/q16.h"

#define Q30_ONE ((int32_t)1 << 30)
#define K_MAX31 ((int32_t)1 << 30)       /* largest inclination low-pass factor, 1/2 */
#define SQRT2_Q16 IMUQ_Q16_C(1.41421356237309504880)
#define RATE25_PER_MDPS_Q16 38380196u    /* 2^25 pi / 180000, Q16 */
#define Q16_PER_MDPS_Q16 74961u          /* 2^16 pi / 180000, Q16 */
#define ACCEL_MAX_Q16 (INT32_C(16) << 16)        /* input clamp, g */
#define U10_MAX 32767                    /* regressor rate clamp: 32 rad/s in Q10 */
#define SMALL_TURN (INT32_C(1) << 20)           /* per-sample turn below 2^-10 rad (Q30): the 16-bit products */

/* Out of line on Cortex-M0 (flash), inlined elsewhere; the phases out of line everywhere (PHASE, ahrs_core.h). */
#if (defined(__ARM_ARCH_6M__) || defined(__AVR__)) && defined(__GNUC__)
#define HOT static __attribute__((noinline))
#else
#define HOT static inline
#endif
/* Small helpers out of line on Cortex-M0 (flash; clamp32 is also called per sample, ~55-75 instructions per update
 * on M0), left to the compiler elsewhere */
#if (defined(__ARM_ARCH_6M__) || defined(__AVR__)) && defined(__GNUC__)
#define BLOCK static __attribute__((noinline))
#else
#define BLOCK static
#endif

/* The covariance is block diagonal (bias, scale: the cross-covariance is not kept): p[PIDX[i][j]] for i, j in one
 * block (0..2 bias, 3..5 scale), each block a packed symmetric 3x3. */
static const unsigned char PIDX[6][6] = {{0, 1, 2, 0, 0, 0}, {1, 3, 4, 0, 0, 0}, {2, 4, 5, 0, 0, 0},
                                         {0, 0, 0, 6, 7, 8}, {0, 0, 0, 7, 9, 10}, {0, 0, 0, 8, 10, 11}};
/* i mod 3 for i < 5: the cyclic index pairs (i + 1, i + 2) of a cross product's component i */
static const unsigned char CYC[5] = {0, 1, 2, 0, 1};

BLOCK int32_t clamp32(int32_t v, int32_t lo, int32_t hi) { return v < lo ? lo : (v > hi ? hi : v); }
static int64_t clamp64(int64_t v, int64_t lo, int64_t hi) { return v < lo ? lo : (v > hi ? hi : v); }
/* saturating a + b, a - b (no wider type); the per-sample code inlines them, the per-block code calls sat_add,
 * sat_sub (below) */
FX_INLINE int32_t sat_add_inline(int32_t a, int32_t b)
{
    if (b > 0 ? a > INT32_MAX - b : a < INT32_MIN - b) return b > 0 ? INT32_MAX : INT32_MIN;
    return a + b;
}
FX_INLINE int32_t sat_sub_inline(int32_t a, int32_t b)
{
    if (b < 0 ? a > INT32_MAX + b : a < INT32_MIN + b) return b < 0 ? INT32_MAX : INT32_MIN;
    return a - b;
}

/* round(a r / 2^15) for any a and |r| <= 2^15: exact (ties away from zero), saturated; two 16x16 products:
 * |a| r / 2^15 = 2 (|a| >> 16) |r| + (|a| & 0xFFFF) |r| / 2^15 with both products below 2^31. */
FX_INLINE int32_t mul_q15_inline(int32_t a, int32_t r)
{
    uint32_t ua = fx_uabs(a), ur = fx_uabs(r);
    uint32_t hi = (ua >> 16) * ur, lo = (ua & 0xFFFFu) * ur;
    uint32_t m = 2u * hi + ((lo + 0x4000u) >> 15);
    if (m > 0x7FFFFFFFu) m = 0x7FFFFFFFu;
    return (a < 0) != (r < 0) ? -(int32_t)m : (int32_t)m;
}

/* Out of line on Cortex-M0 for the code that runs once per block (flash): mul_q15, and the 64-bit helpers */
HOT int32_t mul_q15(int32_t a, int32_t r) { return mul_q15_inline(a, r); }
HOT int32_t sat_add(int32_t a, int32_t b) { return sat_add_inline(a, b); }
HOT int32_t sat_sub(int32_t a, int32_t b) { return sat_sub_inline(a, b); }
HOT int64_t smul(int32_t a, int32_t b) { return fx_smul64(a, b); }
HOT int32_t mulr(int32_t a, int32_t b, unsigned n) { return fx_mulr(a, b, n); }
HOT int64_t rnd64(int64_t x, unsigned n) { return fx_rshift64(x, n); } /* any x, 1 <= n <= 62 */
HOT int32_t rnd32(int32_t x, unsigned n) { return fx_round32(x, n); }
HOT int32_t sat32(int64_t x) { return fx_sat32(x); }
HOT int32_t rnd64s(int64_t x, unsigned n) { return fx_sat32(fx_rshift64(x, n)); } /* rnd64, saturated to int32 */

/* A factor as mantissa and exponent: value m / 2^(15 + e), |m| in [2^14, 2^15] (or 0); x * value is
 * mul_q15(x, m) shifted by e (rounded right, or saturating left): ~15 significant bits. */
typedef struct { int32_t m; int e; } fac_t;
static fac_t fac_make(int32_t v, int q) /* v / 2^q */
{
    fac_t f;
    uint32_t u = fx_uabs(v);
    int e = q - 15;
    f.m = 0; f.e = 0;
    if (u == 0) return f;
    while (u > (1u << 15)) { u = (u + 1u) >> 1; e--; }
    while (u < (1u << 14)) { u <<= 1; e++; }
    f.m = v < 0 ? -(int32_t)u : (int32_t)u;
    f.e = e;
    return f;
}
HOT int32_t fac_mul(int32_t x, fac_t f)
{
    int32_t p = mul_q15(x, f.m);
    if (f.e > 0) return f.e > 31 ? 0 : fx_round32(p, (unsigned)f.e);
    if (f.e < 0) {
        int sh = -f.e;
        uint32_t u = fx_uabs(p);
        if (sh >= 31 || u > (0x7FFFFFFFu >> sh)) return p < 0 ? INT32_MIN : (p > 0 ? INT32_MAX : 0);
        return p < 0 ? -(int32_t)(u << sh) : (int32_t)(u << sh);
    }
    return p;
}

/* mdeg/s -> rate25 and Q16 rad/s (rounded) */
HOT int32_t mdps_to_rate25(uint32_t mdps) { return (int32_t)((fx_umul64(mdps, RATE25_PER_MDPS_Q16) + 32768u) >> 16); }
static uint32_t mdps_to_q16(uint32_t mdps) { return (uint32_t)((fx_umul64(mdps, Q16_PER_MDPS_Q16) + 32768u) >> 16); }
/* round(num * 2^sh / den) for den > 0 (init and estimator block only: a 64-bit division), saturated to int32 */
static int32_t ratio(uint64_t num, unsigned sh, uint64_t den)
{
    uint64_t r;
    while (sh > 0 && num < ((uint64_t)1 << 62)) { num <<= 1; sh--; }
    while (sh > 0) { den >>= 1; sh--; }
    if (den == 0) return INT32_MAX;
    r = (num + den / 2u) / den;
    return r > 0x7FFFFFFFu ? INT32_MAX : (int32_t)r;
}
/* low-pass factor k = dt x w (w per us, Q40) in Q31, at most kmax */
BLOCK int32_t lp_k31(uint32_t w40, uint32_t dt_us, int32_t kmax)
{
    uint64_t k = fx_umul64(w40, dt_us) >> 9;
    return k > (uint64_t)kmax ? kmax : (int32_t)k;
}
/* state-variable low-pass, damping 1/sqrt 2 (as ahrs_f32.c): v += k (x - y) - sqrt2 k v; y += k v */
HOT void svf(int32_t *v, int32_t *y, int32_t x, fac_t k, fac_t kd)
{
    *v = sat_sub(sat_add(*v, fac_mul(sat_sub(x, *y), k)), fac_mul(*v, kd));
    *y = sat_add(*y, fac_mul(*v, k));
}
/* the same on 16-bit state (the estimator's regressor low-passes), saturating */
static void svf16(int16_t *v, int16_t *y, int32_t x, fac_t k, fac_t kd)
{
    int32_t vv = *v, yy = *y;
    vv = sat_sub(sat_add(vv, fac_mul(sat_sub(x, yy), k)), fac_mul(vv, kd));
    vv = clamp32(vv, -32768, 32767);
    yy = clamp32(sat_add(yy, fac_mul(vv, k)), -32768, 32767);
    *v = (int16_t)vv;
    *y = (int16_t)yy;
}
static void svf_factors(int32_t k31, fac_t *k, fac_t *kd)
{
    *k = fac_make(k31, 31);
    *kd = fac_make(mulr(k31, SQRT2_Q16, 16), 31);
}

/* R(q) in Q15 (|entry| <= 2^15) from the Q15-rounded Q30 quaternion q (body -> frame of q, row-major; roundings
 * ties up). The products are below 2^30 and, q being unit, the sums stay below 2^30 (|xy - wz| <= 1/2,
 * y^2 + z^2 <= 1). */
HOT void rot_q15(const int32_t q[4], int32_t r[9])
{
    int32_t w = fx_round_up32(q[0], 15), x = fx_round_up32(q[1], 15), y = fx_round_up32(q[2], 15);
    int32_t z = fx_round_up32(q[3], 15);
    r[0] = fx_round_up32(Q30_ONE - y * y - z * z - y * y - z * z, 15);
    r[1] = fx_round_up32(x * y - w * z, 14);
    r[2] = fx_round_up32(x * z + w * y, 14);
    r[3] = fx_round_up32(x * y + w * z, 14);
    r[4] = fx_round_up32(Q30_ONE - x * x - z * z - x * x - z * z, 15);
    r[5] = fx_round_up32(y * z - w * x, 14);
    r[6] = fx_round_up32(x * z - w * y, 14);
    r[7] = fx_round_up32(y * z + w * x, 14);
    r[8] = fx_round_up32(Q30_ONE - x * x - y * y - x * x - y * y, 15);
}

/* Row i of rot_q15 alone (the same roundings, the same values): with v = (x, y, z), R[i][i] = 1 - 2 (v_{i+1}^2 +
 * v_{i+2}^2), R[i][i+1] = 2 (v_i v_{i+1} - w v_{i+2}), R[i][i+2] = 2 (v_i v_{i+2} + w v_{i+1}), indices mod 3 */
HOT void rot_row_q15(const int32_t q[4], int i, int32_t r[3])
{
    int32_t w = fx_round_up32(q[0], 15), a = fx_round_up32(q[1 + i], 15), b = fx_round_up32(q[1 + CYC[i + 1]], 15);
    int32_t c = fx_round_up32(q[1 + CYC[i + 2]], 15);
    r[i] = fx_round_up32(Q30_ONE - b * b - c * c - b * b - c * c, 15);
    r[CYC[i + 1]] = fx_round_up32(a * b - w * c, 14);
    r[CYC[i + 2]] = fx_round_up32(a * c + w * b, 14);
}
/* Renormalise a Q30 quaternion that is near unit length (Newton steps (3 - |q|^2) / 2 while it is off by more
 * than 2^-16); a far one (|q|^2 < 1/4 or > 2) by the general routine. The Newton part returns 1 for a far one
 * and renorm_q30 calls the general routine from its caller's frame (not below the Newton part's). */
static int renorm_near_q30(int32_t q[4])
{
    int i, j;
    for (i = 0; i < 6; i++) {
        int64_t acc = 0;
        int32_t n2, sc;
        for (j = 0; j < 4; j++) acc += smul(q[j], q[j]);
        if (acc < ((int64_t)1 << 58) || acc > ((int64_t)1 << 61)) return 1; /* 1/4, 2 */
        n2 = (int32_t)(acc >> 30); /* acc >= 0 */
        if (n2 - Q30_ONE < (1 << 14) && Q30_ONE - n2 < (1 << 14)) return 0;
        sc = (int32_t)((3u * (uint32_t)Q30_ONE - (uint32_t)n2) >> 1);
        for (j = 0; j < 4; j++) q[j] = mulr(q[j], sc, 30);
    }
    return 0;
}
FX_INLINE void renorm_q30(int32_t q[4])
{
    if (renorm_near_q30(q)) imuq_fx_normalize4(q);
}

/* q (Q30) rounded to Q15 */
static void q30_to_q15(const int32_t q[4], int32_t r[4])
{
    int i;
    for (i = 0; i < 4; i++) r[i] = fx_round32(q[i], 15);
}

/* Hamilton product a (x) b of Q30 quaternions, rounded */
static void qmul_q30(const int32_t a[4], const int32_t b[4], int32_t p[4])
{
    int i, k;
    for (i = 0; i < 4; i++) {
        int64_t acc = 0;
        for (k = 0; k < 4; k++) {
            int64_t t = smul(a[imuq_qmul_table[i][k][0]], b[imuq_qmul_table[i][k][1]]);
            acc += imuq_qmul_table[i][k][2] > 0 ? t : -t;
        }
        p[i] = rnd64s(acc, 30);
    }
}

/* 1 / |v| (v in g Q25) as Q14 (1/g), for |v| >= 1/2 g; 0 when shorter (no fast normalisation) */
static int32_t rinv_exact(const int32_t v[3])
{
    uint64_t v2 = 0;
    uint32_t m;
    int i;
    for (i = 0; i < 3; i++) v2 += (uint64_t)smul(v[i], v[i]);
    m = (uint32_t)fx_isqrt64(v2); /* |v|, Q25 */
    if (m < (UINT32_C(1) << 24)) return 0;
    return (int32_t)((((uint64_t)1 << 39) + m / 2u) / m);
}

static void sums_reset_sub(imuq_ahrs_q16_t *f);
static void sums_reset_est(imuq_ahrs_q16_t *f);

void imuq_ahrs_init_q16(imuq_ahrs_q16_t *f, const imuq_ahrs_settings_t *sp)
{
    imuq_ahrs_settings_t s;
    uint64_t sb2, sm2, sr2, sw2;
    uint32_t gq;
    int i;
    imuq_ahrs_settings_copy(&s, sp != NULL ? sp : &imuq_ahrs_settings_default_value);
    imuq_ahrs_settings_clamp(&s);
    imuq_ahrs_core_reset(&f->core, &s);
    f->w_acc = (uint32_t)ratio((uint32_t)SQRT2_Q16, 24, s.tau_acc_us); /* sqrt2 (Q16) x 2^24 / tau: Q40 */
    f->w_rest = (uint32_t)ratio((uint32_t)SQRT2_Q16, 24, s.tau_rest_us);
    f->w_mot = f->w_acc;
    f->k_rf = (uint32_t)ratio(1u, 40, s.rest_filter_us);
    f->k_l40 = (uint32_t)ratio(1u, 40, s.tau_acc_us);
    gq = mdps_to_q16(s.rest_gyro_mdps);
    f->rest_g2 = gq >= 65536u ? UINT32_MAX : gq * gq;
    gq = (s.rest_accel_mg * 65536u + 500u) / 1000u;
    f->rest_a2 = gq >= 65536u ? UINT32_MAX : gq * gq;
    f->sb25 = mdps_to_rate25(s.bias_sigma_init_mdps);
    f->ss30 = ratio(s.scale_sigma_init_ppm, 30, 1000000u);
    f->inv_sb = ratio(1u, 40, (uint32_t)f->sb25); /* 2^40 / sb25: rate25 -> normalised Q20 */
    /* sqrt2 sqrt(sigma_b0 / 1 s) 2^40 / 10^6 = sqrt(sb25 2^56) / 10^6 (sb25 < 2^23), rounded */
#if IMUQ_AHRS_MOTION_TIME_US != 1000000u
#error "w_l40 is written for IMUQ_AHRS_MOTION_TIME_US = 1 s (the float twin reads the constant)"
#endif
    f->w_l40 = (uint32_t)((fx_isqrt64_round((uint64_t)(uint32_t)f->sb25 << 40) * 256u + 500000u) / 1000000u);
    f->rho20 = ratio(fx_umul64((uint32_t)f->ss30, 0x100000u), 0, fx_umul64((uint32_t)f->sb25, 32u)); /* ss/sb, s/rad */
    /* normalised variances: (sigma / sigma_init)^2; process noise per second (walk^2 / 100 s) */
    sb2 = fx_umul64(s.bias_sigma_init_mdps, s.bias_sigma_init_mdps);
    sm2 = fx_umul64(s.bias_sigma_motion_mdps, s.bias_sigma_motion_mdps);
    sr2 = fx_umul64(s.bias_sigma_rest_mdps, s.bias_sigma_rest_mdps);
    sw2 = fx_umul64(s.bias_walk_mdps, s.bias_walk_mdps);
    f->vb30 = ratio(sw2, 30, sb2 * 100u);
    f->vs30 = s.scale_sigma_init_ppm ? ratio(fx_umul64(s.scale_walk_ppm, s.scale_walk_ppm), 30,
                                             fx_umul64(s.scale_sigma_init_ppm, s.scale_sigma_init_ppm) * 100u)
                                     : 0;
    f->sm30 = ratio(sm2, 30, sb2);
    f->sr30 = ratio(sr2, 30, sb2);
    /* W = sigma^4 / (V T) + sigma^2 with V = walk^2 / 100 s, normalised by sb2: w = 100 s sm2^2 / (sw2 sb2)
     * (Q20 seconds; <= 100 x 10^16 / 1: the products fit 64 bits) and W = w / T + sm2 / sb2 per block */
    f->wm20 = ratio(100u * sm2 * sm2, 20, sw2 * sb2);
    f->wr20 = ratio(100u * sr2 * sr2, 20, sw2 * sb2);
    f->clip20 = ratio(s.motion_clip_mdps, 20, s.bias_sigma_init_mdps);
    f->bmax25 = mdps_to_rate25(s.bias_max_mdps);
    f->smax30 = ratio(s.scale_max_ppm, 30, 1000000u);
    imuq_integrate_init_q16(&f->gyr, imuq_quat_identity_q16());
    f->acc[0] = Q30_ONE; f->acc[1] = f->acc[2] = f->acc[3] = 0;
    { /* everything after q_acc starts at zero (the latched blocks' copies too), as bytes (one loop, flash) */
        unsigned char *z = (unsigned char *)f + offsetof(imuq_ahrs_q16_t, lp_v);
        size_t k;
        for (k = 0; k < sizeof *f - offsetof(imuq_ahrs_q16_t, lp_v); k++) z[k] = 0;
    }
    for (i = 0; i < 6; i++) f->p[PIDX[i][i]] = i < 3 || s.scale_sigma_init_ppm ? Q30_ONE : 0;
}

/* ---- phases (the same in ahrs_f32.c) ---- */

static void sums_reset_sub(imuq_ahrs_q16_t *f)
{
    int i;
    for (i = 0; i < 3; i++) f->ai_sum[i] = f->g_sum[i] = f->a_sum[i] = 0;
}
static void sums_reset_est(imuq_ahrs_q16_t *f)
{
    int i;
    for (i = 0; i < 9; i++) f->gsum[i] = f->usum[i] = 0;
    for (i = 0; i < 3; i++) f->phi[i] = 0;
}
/* round(sum / n), ties away from zero (one 32-bit division) */
static int32_t mean32(int32_t sum, uint32_t n)
{
    uint32_t u = fx_uabs(sum), q = (u + n / 2u) / n;
    return sum < 0 ? -(int32_t)q : (int32_t)q;
}

PHASE void phase_initialise(imuq_ahrs_q16_t *f, const int32_t g[3], const int32_t a[3])
{
    int32_t q[4];
    uint64_t a2 = 0;
    int i;
    for (i = 0; i < 3; i++) a2 += (uint64_t)smul(a[i], a[i]);
    /* shortest rotation from a to z: (|a| + az, ay, -ax, 0), normalised */
    q[0] = sat32((int64_t)fx_isqrt64(a2) + a[2]);
    q[1] = a[1];
    q[2] = -a[0];
    q[3] = 0;
    if (q[0] <= 0 && q[1] == 0 && q[2] == 0) { q[0] = 0; q[1] = 1; } /* upside down: 180 deg about x */
    imuq_fx_normalize4(q);
    for (i = 0; i < 4; i++) f->acc[i] = q[i];
    imuq_integrate_init_q16(&f->gyr, imuq_quat_identity_q16());
    for (i = 0; i < 3; i++) {
        f->lp_y[i] = a[i] * 512; /* Q16 -> Q25 (|a| <= 16 g) */
        f->lp_v[i] = 0;
        f->rg_y[i] = g[i];
        f->ra_y[i] = a[i];
    }
    f->rinv = rinv_exact(f->lp_y);
    f->ms_g = f->ms_a = f->ms_l = 0;
    sums_reset_sub(f);
    sums_reset_est(f);
}

/* The low-pass factors of a block of t_us: which 0, 1 = k, sqrt2 k of the motion low-pass, 2, 3 = those of the
 * rest low-pass, 4 = t / rest_filter_us (at most 1). */
static fac_t factor(const imuq_ahrs_q16_t *f, uint32_t t_us, int which)
{
    fac_t k, kd;
    if (which == 4) return fac_make(lp_k31(f->k_rf, t_us, INT32_MAX), 31);
    svf_factors(lp_k31(which < 2 ? f->w_mot : f->w_rest, t_us, K_MAX31), &k, &kd);
    return (which & 1) ? kd : k;
}

/* squared deviation d (value in Q(16 + sh)) as Q26 (the square in Q32 / 64), |d| clamped to 1/2 */
HOT uint32_t dev2(int32_t d, unsigned sh)
{
    int32_t v = clamp32(sh ? fx_round32(d, sh) : d, -32768, 32768);
    return (uint32_t)(v * v) >> 6;
}
static uint32_t q26_to_q32(uint32_t v) { return v > 0x3FFFFFFu ? UINT32_MAX : v << 6; }
/* mean-square tracker: ms += k (x - ms), Q32 */
BLOCK uint32_t ms_step(uint32_t ms, uint32_t x, fac_t k)
{
    /* in Q30 to keep the difference in int32 (x, ms < 2^32) */
    int32_t d = (int32_t)(x >> 2) - (int32_t)(ms >> 2);
    int64_t r = (int64_t)ms + 4 * (int64_t)fac_mul(d, k);
    return r < 0 ? 0u : (r > 0xFFFFFFFF ? 0xFFFFFFFFu : (uint32_t)r);
}

/* One sample as the update takes it (in the entry's frame; the phases take its address): g rate25 (clipped), a
 * Q16 g (clamped; accel_ok: usable), sat: a gyro axis at its full scale; w the corrected rate and u10 the
 * regressor's rate (phase_strapdown); end: the blocks that ended with it (imuq_ahrs_core_tick), or -1 when the
 * update is complete (initialisation, dt = 0). */
typedef struct {
    int32_t g[3], a[3], u10[3];
    imuq_rate25_t w;
    int accel_ok, sat, end;
} sample_q16_t;

/* Strapdown (per sample): the corrected rate w = (1 + scale) (gyro - bias), which phase_sample integrates into
 * q_gyr (imuq_integrate_step_q16, called beside this, not below it: the stack); u10 = gyro - bias in Q10 (clamped
 * to +-32 rad/s) for the regressor. */
PHASE void phase_strapdown(imuq_ahrs_q16_t *f, sample_q16_t *s)
{
    int32_t r[3];
    int i;
    for (i = 0; i < 3; i++) {
        int32_t u = sat_sub_inline(s->g[i], f->b25[i]);
        r[i] = sat_add_inline(u, fx_mulr(u, f->k30[i], 30));
        s->u10[i] = clamp32(fx_round32(u, 15), -U10_MAX, U10_MAX);
    }
    s->w.x = r[0]; s->w.y = r[1]; s->w.z = r[2];
}

/* Sums (per sample), 16x16 products: R_gyr a (Q15 x Q11 = Q26: |a| < 27.8 g), gyro, accelerometer and their
 * squared deviations from the rest low-passes; R_gyr and R_gyr diag(u) (Q15 x Q10 -> Q14). The per-sample
 * roundings are to nearest with ties up (fx_round_up32: branch-free), the block-level ones ties away from zero. */
PHASE void phase_accumulate(imuq_ahrs_q16_t *f, const int32_t g[3], const int32_t a[3], int accel_ok,
                            const int32_t u10[3])
{
    int32_t a11[3], rg[9];
    int i, j;
    rot_q15(f->gyr.q, rg);
    for (i = 0; i < 3; i++) a11[i] = clamp32(fx_round_up32(a[i], 5), -32767, 32767);
    for (i = 0; i < 3; i++) {
        f->g_sum[i] += fx_round_up32(g[i], 6); /* rate25 -> Q19: 64 samples fit int32 */
        if (accel_ok) {
            f->ai_sum[i] += fx_round_up32(rg[3 * i] * a11[0] + rg[3 * i + 1] * a11[1] + rg[3 * i + 2] * a11[2], 6); /* Q20 */
            f->a_sum[i] += a[i];
        }
        for (j = 0; j < 3; j++) {
            f->gsum[3 * i + j] += rg[3 * i + j];
            f->usum[3 * i + j] += fx_round_up32(rg[3 * i + j] * u10[j], 11); /* Q25 -> Q14 */
        }
    }
}

/* Rest (per inclination block): the low-passes follow the block's means (first order, rest_filter_us), the
 * mean squares the squared deviation of the block's mean from them (motion of frequencies above the block rate
 * averages out: a vibrating, still device is at rest); a block is still when every sample had a usable
 * accelerometer, nothing saturated and both mean squares are below their thresholds. */
PHASE uint32_t phase_rest(imuq_ahrs_q16_t *f, uint32_t fl)
{
    uint32_t t = f->core.sub_time, n = f->core.sub_n, na = f->core.sub_na;
    fac_t k = factor(f, t, 4);
    int i, s, still, seed = f->core.rest_seed;
    f->core.rest_seed = 0;
    for (s = 0; s < 2; s++) { /* 0: the gyro (rate25 from the Q19 sums), 1: the accelerometer (g Q16; na > 0) */
        const int32_t *sum = s ? f->a_sum : f->g_sum;
        int32_t *y = s ? f->ra_y : f->rg_y;
        uint32_t cnt = s ? na : n, dv = 0, *ms = s ? &f->ms_a : &f->ms_g;
        if (cnt == 0) break;
        for (i = 0; i < 3; i++) {
            int32_t m = mean32(sum[i], cnt);
            if (!s) m = sat32((int64_t)m * 64);
            if (seed) y[i] = m;
            int32_t d = sat_sub(m, y[i]);
            dv += dev2(d, s ? 0u : 9u);
            y[i] = sat_add(y[i], fac_mul(d, k));
        }
        *ms = seed ? 0u : ms_step(*ms, q26_to_q32(dv), k);
    }
    still = na == n && !(f->core.sub_flags & IMUQ_AHRS_FLAG_GYRO_SATURATED) && f->ms_g < f->rest_g2 &&
            f->ms_a < f->rest_a2;
    if ((fl & IMUQ_AHRS_FLAG_CALIBRATING) && !still) f->cal_moved = 1;
    return imuq_ahrs_core_rest(&f->core, fl, still, t);
}

/* Linear-acceleration level (per inclination block, before the low-pass), as ahrs_f32.c: d = ai - y in g Q15,
 * components clamped to 1/2 g, its squared horizontal part |d|^2 - (d.z_I)^2 (Q30; 16x16 products, the sums
 * below 2^31 by Cauchy-Schwarz) into the first-order low-pass of factor max(t / tau_acc, 1/n) (Q32). */
BLOCK void lin_level(imuq_ahrs_q16_t *f, const int32_t ai[3], const int32_t z[3], uint32_t t)
{
    int32_t d, dz = 0, kn, k31 = lp_k31(f->k_l40, t, INT32_MAX);
    uint32_t d2 = 0, z2;
    int i;
    for (i = 0; i < 3; i++) {
        d = clamp32(rnd32(sat_sub(ai[i], f->lp_y[i]), 10), -16384, 16384); /* Q25 -> Q15 */
        d2 += (uint32_t)(d * d);
        dz += d * z[i];
    }
    dz = rnd32(dz, 15);
    z2 = (uint32_t)(dz * dz);
    d2 = d2 > z2 ? d2 - z2 : 0u;
    kn = (int32_t)(UINT32_C(0x7FFFFFFF) / imuq_ahrs_core_lin_n(&f->core)); /* lin_n >= 1: unsigned division */
    f->ms_l = ms_step(f->ms_l, d2 << 2, fac_make(k31 > kn ? k31 : kn, 31));
}

/* Inclination (per inclination block): y = low-pass of the block's mean R_gyr a; the correction turns q_acc's
 * "up" in the quasi-inertial frame, z_I (row 3 of R_acc), onto n = y / |y|: q_acc <- q_acc (x) (1, c),
 * c = (d x z_I) / 2 with d = n - (n.z_I) z_I, for a small turn (|d| < 2^-10: the shortest arc to O(turn^3);
 * 16x16 products of the Q15 quaternion and z_I with d and c in Q25), the exact shortest arc otherwise. 1/|y|
 * changes slowly and is refreshed once per estimator block. The turns are summed for the estimator. In two
 * steps (incl_lowpass, incl_turn) on successive updates. */

/* z_I = R_acc^T e_z (Q15): q_acc's "up" in the quasi-inertial frame, from the Q15-rounded q_acc */
HOT void up_q15(const int32_t q[4], int32_t z[3])
{
    int32_t w = rnd32(q[0], 15), x = rnd32(q[1], 15), y = rnd32(q[2], 15), zz = rnd32(q[3], 15);
    z[0] = rnd32(x * zz - w * y, 14);
    z[1] = rnd32(y * zz + w * x, 14);
    z[2] = rnd32(Q30_ONE - x * x - y * y - x * x - y * y, 15);
}

/* the inclination's first step: the linear-acceleration level and the low-pass of the block's mean */
PHASE void incl_lowpass(imuq_ahrs_q16_t *f, uint32_t fl)
{
    uint32_t t = f->core.pend_sub_time, na = f->core.pend_na, avg = imuq_ahrs_core_average(&f->core);
    int slow = (fl & (IMUQ_AHRS_FLAG_AT_REST | IMUQ_AHRS_FLAG_RECOVERING)) != 0;
    fac_t k = factor(f, t, slow ? 2 : 0), kd = factor(f, t, slow ? 3 : 1);
    int32_t z[3], ai[3];
    int i;
    f->core.incl_pend = 2;
    up_q15(f->acc, z);
    for (i = 0; i < 3; i++) ai[i] = sat32((int64_t)mean32(f->ai_p[i], na) * 32); /* Q20 -> Q25 */
    lin_level(f, ai, z, t);
    for (i = 0; i < 3; i++) {
        if (avg) { /* start-up: the running mean, y += round((x - y) / n) */
            f->lp_y[i] = sat_add(f->lp_y[i], mean32(sat_sub(ai[i], f->lp_y[i]), avg));
            f->lp_v[i] = 0;
        } else {
            svf(&f->lp_v[i], &f->lp_y[i], ai[i], k, kd);
        }
    }
}

/* The turn's operands (in phase_step's frame: incl_turn and incl_arc run side by side below it): n the low-pass's
 * direction, z_I, their dot product, c the correction (n x z_I / 2 or the small turn's), Q30. */
typedef struct {
    int32_t n[3], z[3], c[3], dot;
} turn_q16_t;

/* a large turn: q_acc <- q_acc (x) the shortest arc (1 + n.z_I, n x z_I) normalised, in Q30; c = n x z_I / 2 */
PHASE void incl_arc(int32_t q[4], turn_q16_t *t)
{
    const int32_t *n = t->n, *z = t->z, dot = t->dot;
    int32_t r[4], p[4], *c = t->c;
    int i;
    r[0] = sat32((int64_t)Q30_ONE + dot);
    for (i = 0; i < 3; i++) { /* r = 2c (saturated) */
        int j = CYC[i + 1], m = CYC[i + 2];
        c[i] = rnd32(sat_sub(mul_q15(n[j], z[m]), mul_q15(n[m], z[j])), 1);
        r[i + 1] = sat_add(c[i], c[i]);
    }
    if (r[0] < (1 << 8) && r[1] == 0 && r[2] == 0 && r[3] == 0) { r[0] = 0; r[1] = Q30_ONE; } /* opposite */
    imuq_fx_normalize4(r);
    qmul_q30(q, r, p);
    renorm_q30(p);
    for (i = 0; i < 4; i++) q[i] = p[i];
}

/* the inclination's second step: the correction from the low-pass's direction; returns 1 when it is a large turn
 * (incl_arc is due, with *t), 2 a small one (incl_small is due), 0 when there is no direction */
PHASE int incl_turn(imuq_ahrs_q16_t *f, turn_q16_t *t)
{
    int32_t *n = t->n, *z = t->z, *c = t->c, dot, *q = f->acc;
    int i, small;
    f->core.incl_pend = 0;
    up_q15(q, z);
    if (f->rinv != 0) {
        for (i = 0; i < 3; i++) n[i] = sat32((int64_t)mul_q15(f->lp_y[i], f->rinv) * 64); /* Q30 */
    } else { /* |y| < 1/2 g: exactly */
        uint64_t e2 = 0;
        uint32_t m;
        for (i = 0; i < 3; i++) e2 += (uint64_t)smul(f->lp_y[i], f->lp_y[i]);
        m = (uint32_t)fx_isqrt64(e2);
        if (m <= (UINT32_C(1) << 20)) return 0; /* |y| <= 1/32 g: no direction */
        for (i = 0; i < 3; i++) { /* y 2^30 / m truncated, as sign and magnitude (an unsigned 64-bit division) */
            uint64_t u = ((uint64_t)fx_uabs(f->lp_y[i]) << 30) / m;
            n[i] = sat32(f->lp_y[i] < 0 ? -(int64_t)u : (int64_t)u);
        }
    }
    /* d = n - (n.z_I) z_I: the part of n off z_I (n's error in length drops out), kept in c for incl_small */
    dot = sat_add(sat_add(mul_q15(n[0], z[0]), mul_q15(n[1], z[1])), mul_q15(n[2], z[2]));
    small = dot > 0;
    for (i = 0; i < 3; i++) {
        c[i] = sat_sub(n[i], mul_q15(dot, z[i])); /* Q30 */
        if (c[i] >= SMALL_TURN || c[i] <= -SMALL_TURN) small = 0;
    }
    t->dot = dot;
    return small ? 2 : 1;
}

/* a small turn (d in t->c, Q30): c = d x z_I / 2 (d in Q25), q_acc <- q_acc + q_acc (x) (0, c) (the Q15 quaternion
 * times c in Q25, 16x16 products, Q40 -> Q30) */
PHASE void incl_small(int32_t q[4], turn_q16_t *t)
{
    const int32_t *z = t->z;
    int32_t *c = t->c, d[3], q15[4], c25[4], t4[4];
    int i;
    for (i = 0; i < 3; i++) d[i] = rnd32(c[i], 5); /* Q25 */
    for (i = 0; i < 3; i++) { /* c = d25 x z_I / 2: Q25 x Q15 / 2 = Q40 / 2 -> Q30 */
        int j = CYC[i + 1], m = CYC[i + 2];
        c[i] = rnd32(d[j] * z[m] - d[m] * z[j], 11);
    }
    c25[0] = 0;
    for (i = 0; i < 3; i++) c25[i + 1] = rnd32(c[i], 5); /* c in Q25 */
    q30_to_q15(q, q15);
    imuq_qmul_i32(q15, c25, t4);
    for (i = 0; i < 4; i++) q[i] = sat_add(q[i], rnd32(t4[i], 10));
}

/* the inclination's two steps (part 0: the low-pass, 1: the turn: small, or the arc; then the correction into the
 * block's sum phi, where the turn has one); t: phase_step's scratch */
static void phase_inclination(imuq_ahrs_q16_t *f, uint32_t fl, int part, turn_q16_t *t)
{
    int32_t *phi = f->core.incl_last ? f->phi_p : f->phi;
    int i;
    if (part == 0) { incl_lowpass(f, fl); return; }
    for (i = 0; i < 3; i++) t->c[i] = 0;
    i = incl_turn(f, t);
    if (i == 1) incl_arc(f->acc, t);
    else if (i == 2) incl_small(f->acc, t);
    for (i = 0; i < 3; i++) phi[i] = sat_add(phi[i], sat_add(t->c[i], t->c[i])); /* c reaches 2^30: 2c saturated */
}

/* One scalar Kalman measurement in normalised units, in four steps: kalman_begin for the bias block, then for
 * the scale block (row h Q20, innovation e Q20, variance w Q20: the scaled innovation, that block's part of P h
 * and of s = h P h + w into the step's scratch), then kalman_apply for either block (the covariance is block
 * diagonal: the two updates are independent).
 * The row is scaled by 2^c (its largest element then in [1/2, 1]: a 15-bit mantissa row, Q15), the innovation by
 * 2^c and the variance by 2^2c: the same measurement, the same update. */
PHASE void kalman_begin(imuq_ahrs_q16_t *f, int32_t h[6], int64_t e20, int64_t w20, int blk)
{
    uint32_t m = 0;
    int sh = 0, c, i, j, i0 = 3 * blk;
    int64_t s, wt;
    if (blk == 0) f->sc_s = 0;
    for (i = 0; i < 6; i++) if (fx_uabs(h[i]) > m) m = fx_uabs(h[i]);
    if (m == 0) return;
    while (m < (1u << 14)) { m <<= 1; sh++; }
    while (m > (1u << 15)) { m = (m + 1u) >> 1; sh--; }
    for (i = 0; i < 6; i++) h[i] = sh >= 0 ? h[i] * (1 << sh) : rnd32(h[i], (unsigned)-sh); /* in place: Q15 */
    c = sh + 5; /* h (as Q15) = h20 (as Q20) x 2^c */
    e20 = clamp64(e20, -((int64_t)1 << 40), (int64_t)1 << 40);
    f->sc_e = sat32(c >= 0 ? e20 * ((int64_t)1 << c) : rnd64(e20, (unsigned)-c));
    /* w x 2^2c in Q27: w20 x 2^(7 + 2c), saturated */
    j = 7 + 2 * c;
    if (w20 <= 0) wt = 0;
    else if (j >= 0) wt = w20 > (((int64_t)1 << 61) >> (j > 61 ? 61 : j)) ? (int64_t)1 << 61 : w20 * ((int64_t)1 << j);
    else wt = -j >= 63 ? 0 : rnd64(w20, (unsigned)-j);
    /* ph = P h (Q27; |ph| <= 6), s = h.ph + w (Q27): block blk's part of both */
    s = blk ? f->sc_s : wt;
    for (i = i0; i < i0 + 3; i++) {
        int64_t acc = 0;
        for (j = i0; j < i0 + 3; j++) acc += mul_q15(f->p[PIDX[i][j]], h[j]);
        f->sc[i] = rnd64s(acc, 3);
        s += mul_q15(f->sc[i], h[i]);
    }
    f->sc_s = s;
}

/* K = ph / s for the states of block blk (0: bias, 1: scale): s = s15 2^ss (s15 in [2^14, 2^15]),
 * inv = 2^29 / s15 (one 32-bit division), so K = mul_q15(ph, inv) / 2^(14 + ss), kept as a factor; then
 * x += K e, P -= K ph^T on that block */
PHASE void kalman_apply(imuq_ahrs_q16_t *f, int blk)
{
    const int32_t *ph = f->sc;
    int ss = 0, i, j, i0 = 3 * blk;
    uint64_t us = (uint64_t)f->sc_s;
    uint32_t inv;
    if (f->sc_s <= 0) return;
    while (us > (1u << 15)) { us = (us + 1u) >> 1; ss++; }
    while (us < (1u << 14)) { us <<= 1; ss--; }
    inv = (UINT32_C(1) << 29) / (uint32_t)us;
    for (i = i0; i < i0 + 3; i++) {
        fac_t kg = fac_make(mul_q15(ph[i], (int32_t)inv), 14 + ss);
        int32_t dx = fac_mul(f->sc_e, kg); /* normalised, Q20 */
        if (i < 3) f->b25[i] = sat_add(f->b25[i], mulr(dx, f->sb25, 20));
        else f->k30[i - 3] = sat_add(f->k30[i - 3], mulr(dx, f->ss30, 20));
        for (j = i; j < i0 + 3; j++) {
            f->p[PIDX[i][j]] = sat_sub(f->p[PIDX[i][j]], sat32((int64_t)fac_mul(ph[j], kg) * 8));
        }
    }
    for (i = i0; i < i0 + 3; i++) if (f->p[PIDX[i][i]] < 0) f->p[PIDX[i][i]] = 0;
}

/* v (per second, Q30) x T (us): (v t / 2^10) x (2^32 / 10^6) / 2^22 in 64 bits (v t <= 2^52), saturated */
static int32_t times_t(int32_t v30, uint32_t t_us)
{
    int64_t a = smul(v30, (int32_t)t_us) / 1024;
    return sat32(a * 4295 / ((int64_t)1 << 22));
}

/* Estimator (per estimator block, in steps over the updates after it), as ahrs_f32.c: regressor rows
 * H = [R, -R diag(rate)] (rows x, y of R = R_acc R_gyr, body -> earth) as R_acc times the latched block's sums
 * (R_acc moves by the small turns only), low-passed like the accelerometer; the measurement is the block's mean
 * correction rate (rows x, y of R_acc phi / T) in motion, the low-passed gyro at rest. */
static int est_slow(uint32_t fl) { return (fl & (IMUQ_AHRS_FLAG_AT_REST | IMUQ_AHRS_FLAG_RECOVERING)) != 0; }
static int est_learns(uint32_t fl) { return !(fl & (IMUQ_AHRS_FLAG_RECOVERING | IMUQ_AHRS_FLAG_GYRO_SATURATED)); }
/* 10^6 / T (T in us) in Q20, one 64/32 division: at most 2^30 for T >= 1 ms (an estimator block is at least
 * inclination_period_us >= 1 ms long, or has ~2000 samples of at least 1 us each), so it fits int32 */
static int32_t per_t(uint32_t t_us) { return (int32_t)((((uint64_t)1000000u << 20) + t_us / 2u) / t_us); }

/* regressor row i, the 16-bit formats of its low-passes: bias entries Q15 (entries of a rotation), scale entries
 * rad/s Q10 (+-32), its product with the estimate rad/s Q15 (|bias| <= 50 deg/s); in two halves: part 0 the bias
 * entries (kept in the step's scratch with their share of the product), part 1 the scale entries and the rest */
PHASE void est_regressor(imuq_ahrs_q16_t *f, int i, int part)
{
    uint32_t t_us = f->core.pend_est_time, n = f->core.pend_est_n;
    const int32_t *sum = part ? f->usum_p : f->gsum_p;
    int32_t ra[3], qn = (int32_t)((UINT32_C(1) << 30) / n); /* 2^30 / n */
    int64_t acc = 0; /* the product with the estimate, rate25 */
    fac_t kb, kbd;
    int j, m;
    svf_factors(lp_k31(est_slow(f->core.pend_est_fl) ? f->w_rest : f->w_mot, t_us, K_MAX31), &kb, &kbd);
    rot_row_q15(f->acc, i, ra);
    for (j = 0; j < 3; j++) {
        int64_t gb = 0;
        int32_t hin;
        for (m = 0; m < 3; m++) gb += mul_q15(sum[3 * m + j], ra[m]); /* Q15 (Q14) x n */
        if (part == 0) {
            hin = f->sc[j] = rnd64s(smul(sat32(gb), qn), 30); /* Q15 */
            acc += rnd64(smul(hin, f->b25[j]), 15);
        } else {
            hin = -rnd64s(smul(sat32(gb), qn), 34); /* rad/s Q10 */
            acc += rnd64(smul(hin, f->k30[j]), 15);
        }
        svf16(&f->h_v[6 * i + 3 * part + j], &f->h_y[6 * i + 3 * part + j], hin, kb, kbd);
    }
    if (part == 0) f->sc_s = acc; /* the bias entries' share of the product */
    else svf16(&f->h_v[12 + i], &f->h_y[12 + i], rnd64s(f->sc_s + acc, 10), kb, kbd); /* rad/s Q15 */
}

/* q_acc renormalised (the small turns lengthen it by turn^2 / 4), 1/|y| refreshed (one Newton step from the last
 * value, exactly when that is far), the process noise of the block's length added */
PHASE void est_prepare(imuq_ahrs_q16_t *f)
{
    uint32_t t_us = f->core.pend_est_time;
    int32_t r = f->rinv, yr[3], vb = times_t(f->vb30, t_us), vs = times_t(f->vs30, t_us);
    int64_t l2 = 0;
    int i;
    renorm_q30(f->acc);
    for (i = 0; i < 3; i++) { yr[i] = r ? mul_q15(f->lp_y[i], r) : 0; l2 += smul(yr[i], yr[i]); } /* Q24 */
    l2 >>= 18; /* |y r|^2, Q30 */
    if (r != 0 && l2 > Q30_ONE / 2 && l2 < 2 * (int64_t)Q30_ONE) {
        r = mulr(r, (int32_t)((3u * (uint32_t)Q30_ONE - (uint32_t)l2) >> 1), 30);
        f->rinv = r > 32768 ? rinv_exact(f->lp_y) : r;
    } else {
        f->rinv = rinv_exact(f->lp_y);
    }
    for (i = 0; i < 3; i++) {
        int32_t *pb = &f->p[PIDX[i][i]], *ps = &f->p[PIDX[3 + i][3 + i]];
        if (*pb < Q30_ONE) *pb = sat_add(*pb, vb) > Q30_ONE ? Q30_ONE : sat_add(*pb, vb);
        if (f->vs30 != 0 && *ps < Q30_ONE) *ps = sat_add(*ps, vs) > Q30_ONE ? Q30_ONE : sat_add(*ps, vs);
    }
}

/* A measurement's operands (in phase_step's frame: est_measure and kalman_begin run side by side below it): the
 * row h Q20, the innovation e and the variance w Q20. */
typedef struct {
    int32_t h20[6];
    int64_t e20, w20;
} meas_q16_t;

/* measurement i's operands for kalman_begin (phase_step calls it with them, for either block: the innovation is
 * computed again for each): at rest the low-passed gyro's axis i, in motion row i:
 * e = -phi_E / T + LP(H x) - LP(H) x (rate25; phi_E = R_acc phi, rad Q30), normalised Q20 and clipped */
PHASE void est_measure(imuq_ahrs_q16_t *f, int i, meas_q16_t *ms)
{
    int32_t kt = per_t(f->core.pend_est_time), *h20 = ms->h20, ra[3];
    int j, m;
    if (f->core.pend_est_fl & IMUQ_AHRS_FLAG_AT_REST) {
        int64_t wv = rnd64(smul(f->wr20, kt), 20) + rnd32(f->sr30, 10);
        int64_t e = rnd64(smul(sat_sub(f->rg_y[i], f->b25[i]), f->inv_sb), 20);
        for (j = 0; j < 6; j++) h20[j] = j == i ? (INT32_C(1) << 20) : 0;
        ms->e20 = clamp64(e, -((int64_t)1 << 30), (int64_t)1 << 30);
        ms->w20 = wv;
    } else {
        int64_t wv = rnd64(smul(f->wm20, kt), 20) + rnd32(f->sm30, 10), pe = 0, e;
        rot_row_q15(f->acc, i, ra);
        for (m = 0; m < 3; m++) pe += mul_q15(f->phi_p[m], ra[m]);
        e = -rnd64(smul(sat32(pe), kt), 25) + 1024 * (int64_t)f->h_y[12 + i]; /* rad Q30 / T -> rate25 */
        for (j = 0; j < 3; j++) {
            e -= rnd64(smul(f->h_y[6 * i + j], f->b25[j]), 15);
            e -= rnd64(smul(f->h_y[6 * i + 3 + j], f->k30[j]), 15);
        }
        e = clamp64(e, INT32_MIN, INT32_MAX);
        e = rnd64(smul((int32_t)e, f->inv_sb), 20); /* normalised Q20 */
        e = clamp64(e, -f->clip20, f->clip20);
        for (j = 0; j < 3; j++) {
            h20[j] = (int32_t)f->h_y[6 * i + j] * 32;                   /* Q15 -> Q20 */
            h20[3 + j] = mulr(f->h_y[6 * i + 3 + j], f->rho20, 10);     /* rad/s Q10 x s/rad Q20 */
        }
        ms->e20 = e;
        ms->w20 = wv;
    }
}

/* the estimates clamped; returns 1 when a bias component is held at its limit (BIAS_LIMIT) */
PHASE int est_finish(imuq_ahrs_q16_t *f)
{
    int i;
    if (est_learns(f->core.pend_est_fl)) {
        for (i = 0; i < 3; i++) {
            f->b25[i] = clamp32(f->b25[i], -f->bmax25, f->bmax25);
            f->k30[i] = clamp32(f->k30[i], -f->smax30, f->smax30);
        }
    }
    for (i = 0; i < 3; i++) if (f->b25[i] >= f->bmax25 || f->b25[i] <= -f->bmax25) return 1;
    return 0;
}

/* Time constant (per estimator block, after the estimator), as ahrs_f32.c: w = w_l x^(1/4) between w_acc and
 * w_rest, x = sigma_h^2 / ms_l normalised (sigma_h^2 = (trace P - z' P z) / 2 with z the body's "up", row z of
 * R_acc R_gyr, Q15; normalised Q30 like P): x in Q28 by one 64/32 division (at most 2^32 - 2^-28), its fourth
 * root in Q16 by two integer square roots (floor), w rounded to nearest; no level yet (ms_l = 0): w_rest. */
PHASE void adapt_tilt(imuq_ahrs_q16_t *f)
{
    int64_t tr = 0, zpz = 0;
    int32_t a[4], b[4], q[4], r[3];
    int i, j;
    /* q_acc (x) q_gyr in Q30: 16x16 products of the Q15-rounded quaternions; both near unit length (renormalised
     * to 2^-16), so every partial sum is at most |q_acc| |q_gyr| (Cauchy-Schwarz) < 2^31 */
    q30_to_q15(f->acc, a);
    q30_to_q15(f->gyr.q, b);
    imuq_qmul_i32(a, b, q);
    rot_row_q15(q, 2, r);
    for (i = 0; i < 3; i++) {
        int64_t pz = 0;
        tr += f->p[PIDX[i][i]];
        for (j = 0; j < 3; j++) pz += smul(f->p[PIDX[i][j]], r[j]); /* Q45 */
        zpz += smul(rnd64s(pz, 15), r[i]);                    /* Q45 */
    }
    f->sc_s = (tr - rnd64(zpz, 15)) / 2; /* Q30, <= 3/2 */
}

/* ... and the time constant from it */
PHASE void adapt_rate(imuq_ahrs_q16_t *f)
{
    int64_t sh = f->sc_s;
    uint32_t w = f->w_rest;
    if (f->ms_l > 0) {
        /* (sh 2^-30) / (ms_l 2^-32) in Q28 = sh 2^30 / ms_l (sh < 2^31: no overflow), at most 2^60 - 1 */
        uint64_t x = sh > 0 ? ((uint64_t)sh << 30) / f->ms_l : 0u, u, wm;
        if (x > ((uint64_t)1 << 60) - 1u) x = ((uint64_t)1 << 60) - 1u;
        u = fx_isqrt64(fx_isqrt64(x << 4) << 16); /* sqrt(x) in Q16 (< 2^32), then its root: x^(1/4) Q16 */
        wm = (fx_umul64(f->w_l40, (uint32_t)u) + 32768u) >> 16;
        w = wm > f->w_rest ? f->w_rest : (uint32_t)wm;
    }
    if (w < f->w_acc) w = f->w_acc;
    f->w_mot = w < f->w_rest ? w : f->w_rest;
}

/* One deferred step of the latched blocks (at most one per update), as ahrs_f32.c. */
PHASE uint32_t phase_step(imuq_ahrs_q16_t *f, uint32_t fl)
{
    union { turn_q16_t t; meas_q16_t m; } sc; /* the operands of the step's two halves */
    int st, i;
    if (f->core.incl_pend) {
        phase_inclination(f, f->core.pend_fl, f->core.incl_pend - 1, &sc.t);
        return fl;
    }
    st = imuq_ahrs_core_est_step(&f->core, &i);
    switch (st) {
    case IMUQ_AHRS_STEP_ROW_BIAS: est_regressor(f, i, 0); break;
    case IMUQ_AHRS_STEP_ROW_SCALE: est_regressor(f, i, 1); break;
    case IMUQ_AHRS_STEP_PREPARE: est_prepare(f); break;
    case IMUQ_AHRS_STEP_PH_BIAS:
    case IMUQ_AHRS_STEP_PH_SCALE:
        est_measure(f, i, &sc.m);
        kalman_begin(f, sc.m.h20, sc.m.e20, sc.m.w20, st == IMUQ_AHRS_STEP_PH_SCALE);
        break;
    case IMUQ_AHRS_STEP_KG_BIAS: kalman_apply(f, 0); break;
    case IMUQ_AHRS_STEP_KG_SCALE: kalman_apply(f, 1); break;
    case IMUQ_AHRS_STEP_FINISH: fl = IMUQ_AHRS_BIAS_LIMIT(fl, est_finish(f)); break;
    case IMUQ_AHRS_STEP_ADAPT_TILT: adapt_tilt(f); break;
    case IMUQ_AHRS_STEP_ADAPT_RATE: adapt_rate(f); break;
    default: break;
    }
    return fl;
}

/* A block's end, as ahrs_f32.c: the rest step, the latch (bfl: the flags of the block, taken before what was still
 * due of the latched blocks ran). */
PHASE uint32_t phase_block_end(imuq_ahrs_q16_t *f, uint32_t fl, int end, uint32_t bfl)
{
    int i;
    fl = phase_rest(f, fl);
    bfl = (bfl & ~IMUQ_AHRS_FLAG_AT_REST) | (fl & IMUQ_AHRS_FLAG_AT_REST);
    for (i = 0; i < 3; i++) f->ai_p[i] = f->ai_sum[i];
    if (end & IMUQ_AHRS_END_EST) {
        for (i = 0; i < 9; i++) { f->gsum_p[i] = f->gsum[i]; f->usum_p[i] = f->usum[i]; }
        for (i = 0; i < 3; i++) f->phi_p[i] = f->phi[i];
        sums_reset_est(f);
    }
    imuq_ahrs_core_latch(&f->core, end, bfl);
    if (end & IMUQ_AHRS_END_EST) imuq_ahrs_core_est_done(&f->core);
    sums_reset_sub(f);
    imuq_ahrs_core_sub_done(&f->core);
    return fl;
}

/* The per-sample part: flags, calibration, initialisation; then the strapdown and the sums (each in its own
 * frame, side by side); returns the flags and sets s->end. */
PHASE uint32_t phase_sample(imuq_ahrs_q16_t *f, sample_q16_t *s, uint32_t dt_us, uint32_t fl)
{
    const int32_t *g = s->g, *a = s->a;
    int32_t a2 = 0;
    int i, accel_ok = s->accel_ok;
    s->end = -1;
    for (i = 0; i < 3; i++) { int32_t v = fx_round32(a[i], 6); a2 += v * v; } /* |a|^2, Q20 from Q10 (< 2^30) */
    if (accel_ok && a2 < 4096) { accel_ok = 0; fl |= IMUQ_AHRS_FLAG_ACCEL_ZERO; } /* |a| < 1/16 g */
    s->accel_ok = accel_ok;
    if (s->sat) fl = imuq_ahrs_core_saturated(&f->core, fl);
    if (!accel_ok) fl |= IMUQ_AHRS_FLAG_ACCEL_REJECTED;
    else {
        if (a2 < 849347 || a2 > 1268777) fl |= IMUQ_AHRS_FLAG_ACCEL_MOVING; /* 0.9^2, 1.1^2 g^2 */
        for (i = 0; i < 3; i++) f->accel[i] = (int16_t)clamp32(fx_round32(a[i], 5), -32767, 32767); /* Q11 */
    }
    if (imuq_ahrs_core_cal_take(&f->core, fl)) {
        if (f->core.cal_n == 1) { f->cal_sum[0] = f->cal_sum[1] = f->cal_sum[2] = 0; f->cal_moved = 0; }
        for (i = 0; i < 3; i++) f->cal_sum[i] = sat_add_inline(f->cal_sum[i], fx_round32(g[i], 10)); /* rad/s Q15 */
    }
    if (!(fl & IMUQ_AHRS_FLAG_INITIALISED)) {
        if (accel_ok) {
            phase_initialise(f, g, a);
            fl = imuq_ahrs_core_initialised(&f->core, fl);
            return imuq_ahrs_core_end(&f->core, fl, 0, s->sat);
        }
        phase_strapdown(f, s); /* before the first usable accelerometer sample: the gyro alone */
        imuq_integrate_step_q16(&f->gyr, s->w, dt_us);
        return imuq_ahrs_core_end(&f->core, fl, dt_us, s->sat);
    }
    if (dt_us == 0) return imuq_ahrs_core_end(&f->core, fl, 0, s->sat);
    phase_strapdown(f, s);
    imuq_integrate_step_q16(&f->gyr, s->w, dt_us);
    phase_accumulate(f, g, a, accel_ok, s->u10);
    s->end = imuq_ahrs_core_tick(&f->core, fl, dt_us, accel_ok);
    return fl;
}

/* The update: the per-sample phases, then at a block's end what is still due of the latched blocks (low sample
 * rates only), the rest step and the latch, else one deferred step; each phase called from here, so the stack is
 * the deepest phase's. */
FX_INLINE uint32_t update(imuq_ahrs_q16_t *f, sample_q16_t *s, uint32_t dt_us, uint32_t fl)
{
    fl = phase_sample(f, s, dt_us, fl);
    if (s->end < 0) return fl;
    if (s->end & IMUQ_AHRS_END_SUB) {
        uint32_t bfl = fl | f->core.sub_flags;
        while (f->core.incl_pend || ((s->end & IMUQ_AHRS_END_EST) && f->core.est_stage)) fl = phase_step(f, fl);
        fl = phase_block_end(f, fl, s->end, bfl);
    } else {
        fl = phase_step(f, fl);
    }
    return imuq_ahrs_core_end(&f->core, fl, dt_us, s->sat);
}

/* The SI entry's input: the gyro clipped to the full scale of the settings' range (saturated), the accelerometer
 * to +-16 g. (Counts converted by the raw entry are within both by construction.) */
static int clip_si(const imuq_ahrs_q16_t *f, int32_t g[3], int32_t a[3])
{
    int32_t fs = imuq_gyro_to_rate25(32767, (imuq_gyro_range_t)f->core.gyro_range);
    int i, sat = 0;
    for (i = 0; i < 3; i++) {
        if (g[i] >= fs) { g[i] = fs; sat = 1; }
        if (g[i] <= -fs) { g[i] = -fs; sat = 1; }
        a[i] = clamp32(a[i], -ACCEL_MAX_Q16, ACCEL_MAX_Q16);
    }
    return sat;
}

uint32_t imuq_ahrs_update_q16(imuq_ahrs_q16_t *f, imuq_rate25_t gyro, imuq_vec3_q16_t accel, uint32_t dt_us)
{
    uint32_t fl = imuq_ahrs_core_begin(&f->core, &dt_us);
    sample_q16_t s;
    if ((fl & IMUQ_AHRS_FLAG_DT_ZERO) && (fl & IMUQ_AHRS_FLAG_INITIALISED)) return f->core.flags = fl;
    s.g[0] = gyro.x; s.g[1] = gyro.y; s.g[2] = gyro.z;
    s.a[0] = accel.x; s.a[1] = accel.y; s.a[2] = accel.z;
    s.sat = clip_si(f, s.g, s.a);
    s.accel_ok = 1;
    return update(f, &s, dt_us, fl);
}

/* counts -> rate25 and Q16 g (sensor.h) */
PHASE void raw_input(const imuq_ahrs_q16_t *f, const imuq_raw_t *raw, sample_q16_t *s)
{
    imuq_rate25_t r = imuq_gyro_raw_to_rate25(*raw, (imuq_gyro_range_t)f->core.gyro_range);
    imuq_vec3_q16_t av = imuq_accel_raw_to_g_q16(*raw, (imuq_accel_range_t)f->core.accel_range);
    s->sat = raw->gx >= 32767 || raw->gx <= -32767 || raw->gy >= 32767 || raw->gy <= -32767 || raw->gz >= 32767 ||
             raw->gz <= -32767;
    s->accel_ok = raw->ax < 32767 && raw->ax > -32767 && raw->ay < 32767 && raw->ay > -32767 &&
                  raw->az < 32767 && raw->az > -32767;
    s->g[0] = r.x; s->g[1] = r.y; s->g[2] = r.z;
    s->a[0] = av.x; s->a[1] = av.y; s->a[2] = av.z;
    if (s->sat) (void)clip_si(f, s->g, s->a); /* -32768 counts: clipped to the full scale as the SI entry does */
}

uint32_t imuq_ahrs_update_raw_q16(imuq_ahrs_q16_t *f, imuq_raw_t raw, uint32_t dt_us)
{
    uint32_t fl = imuq_ahrs_core_begin(&f->core, &dt_us);
    sample_q16_t s;
    if ((fl & IMUQ_AHRS_FLAG_DT_ZERO) && (fl & IMUQ_AHRS_FLAG_INITIALISED)) return f->core.flags = fl;
    raw_input(f, &raw, &s);
    return update(f, &s, dt_us, fl);
}

void imuq_ahrs_get_quat_q30_q16(const imuq_ahrs_q16_t *f, int32_t q30[4])
{
    qmul_q30(f->acc, f->gyr.q, q30);
    renorm_q30(q30);
}

imuq_quat_q16_t imuq_ahrs_get_quat_q16(const imuq_ahrs_q16_t *f)
{
    int32_t q[4];
    imuq_quat_q16_t r;
    imuq_ahrs_get_quat_q30_q16(f, q);
    r.w = rnd32(q[0], 14); r.x = rnd32(q[1], 14); r.y = rnd32(q[2], 14); r.z = rnd32(q[3], 14);
    return r;
}

imuq_vec3_q16_t imuq_ahrs_get_euler_q16(const imuq_ahrs_q16_t *f) { return imuq_quat_to_euler_q16(imuq_ahrs_get_quat_q16(f)); }

imuq_vec3_q16_t imuq_ahrs_get_gravity_q16(const imuq_ahrs_q16_t *f)
{
    int32_t q[4];
    imuq_vec3_q16_t v;
    imuq_ahrs_get_quat_q30_q16(f, q);
    v.x = rnd64s(2 * (smul(q[1], q[3]) - smul(q[0], q[2])), 44);
    v.y = rnd64s(2 * (smul(q[2], q[3]) + smul(q[0], q[1])), 44);
    v.z = rnd64s(smul(q[0], q[0]) - smul(q[1], q[1]) - smul(q[2], q[2]) + smul(q[3], q[3]), 44);
    return v;
}

imuq_vec3_q16_t imuq_ahrs_get_linear_accel_q16(const imuq_ahrs_q16_t *f)
{
    imuq_vec3_q16_t g = imuq_ahrs_get_gravity_q16(f), l;
    l.x = sat_sub((int32_t)f->accel[0] * 32, g.x);
    l.y = sat_sub((int32_t)f->accel[1] * 32, g.y);
    l.z = sat_sub((int32_t)f->accel[2] * 32, g.z);
    return l;
}

imuq_vec3_q16_t imuq_ahrs_get_bias_q16(const imuq_ahrs_q16_t *f)
{
    imuq_vec3_q16_t b;
    b.x = imuq_rate25_to_q16(f->b25[0]);
    b.y = imuq_rate25_to_q16(f->b25[1]);
    b.z = imuq_rate25_to_q16(f->b25[2]);
    return b;
}

imuq_vec3_q16_t imuq_ahrs_get_scale_q16(const imuq_ahrs_q16_t *f)
{
    imuq_vec3_q16_t s;
    s.x = rnd32(f->k30[0], 14);
    s.y = rnd32(f->k30[1], 14);
    s.z = rnd32(f->k30[2], 14);
    return s;
}

uint32_t imuq_ahrs_get_flags_q16(const imuq_ahrs_q16_t *f) { return f->core.flags; }

void imuq_ahrs_set_bias_q16(imuq_ahrs_q16_t *f, imuq_vec3_q16_t bias)
{
    const int32_t b[3] = {bias.x, bias.y, bias.z};
    int i;
    for (i = 0; i < 3; i++) f->b25[i] = clamp32(sat32((int64_t)b[i] * 512), -f->bmax25, f->bmax25);
}

void imuq_ahrs_calibrate_start_q16(imuq_ahrs_q16_t *f) { imuq_ahrs_core_cal_start(&f->core); }

int32_t imuq_ahrs_calibrate_finish_q16(imuq_ahrs_q16_t *f)
{
    int32_t n = imuq_ahrs_core_cal_finish(&f->core);
    int i, j;
    if (n < 0) return n;
    if (f->cal_moved) return IMUQ_AHRS_CAL_MOVED;
    for (i = 0; i < 3; i++) {
        /* the mean (rad/s Q15, rounded) -> rate25 */
        f->b25[i] = clamp32(sat32((int64_t)mean32(f->cal_sum[i], (uint32_t)n) * 1024), -f->bmax25, f->bmax25);
        for (j = 0; j < 3; j++) if (j != i) f->p[PIDX[i][j]] = 0;
        f->p[PIDX[i][i]] = f->sr30;
    }
    return n;
}

size_t imuq_ahrs_state_size_q16(void) { return sizeof(imuq_ahrs_q16_t); }

static void put_quat(const imuq_ahrs_q16_t *f, int32_t *out)
{
    imuq_quat_q16_t q = imuq_ahrs_get_quat_q16(f);
    out[0] = q.w; out[1] = q.x; out[2] = q.y; out[3] = q.z;
}

size_t imuq_ahrs_run_q16(imuq_ahrs_q16_t *f, const int32_t *in, const uint32_t *dt_us, size_t n, int32_t *out_q16,
                         uint32_t *out_flags)
{
    size_t i;
    for (i = 0; i < n; i++) {
        imuq_rate25_t g;
        imuq_vec3_q16_t a;
        uint32_t fl;
        g.x = in[6 * i]; g.y = in[6 * i + 1]; g.z = in[6 * i + 2];
        a.x = in[6 * i + 3]; a.y = in[6 * i + 4]; a.z = in[6 * i + 5];
        fl = imuq_ahrs_update_q16(f, g, a, dt_us[i]);
        if (out_q16 != NULL) put_quat(f, &out_q16[4 * i]);
        if (out_flags != NULL) out_flags[i] = fl;
    }
    return n;
}

size_t imuq_ahrs_run_raw_q16(imuq_ahrs_q16_t *f, const int16_t *raw, const uint32_t *dt_us, size_t n,
                             int32_t *out_q16, uint32_t *out_flags)
{
    size_t i;
    for (i = 0; i < n; i++) {
        uint32_t fl = imuq_ahrs_update_raw_q16(f, imuq_raw_from_counts(&raw[6 * i]), dt_us[i]);
        if (out_q16 != NULL) put_quat(f, &out_q16[4 * i]);
        if (out_flags != NULL) out_flags[i] = fl;
    }
    return n;
}

void imuq_ahrs_get_output_q16(const imuq_ahrs_q16_t *f, imuq_ahrs_output_t *out)
{
    out->q = imuq_ahrs_get_quat_q16(f);
    out->bias = imuq_ahrs_get_bias_q16(f);
    out->flags = f->core.flags;
}
