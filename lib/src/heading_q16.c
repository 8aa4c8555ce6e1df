/* Heading from a magnetometer, integer twin (imuq/heading.h): the same phases as heading_f32.c.
 * Number formats: field uT Q16.16 (|component| < 4096 uT = 2^28); the 6-axis attitude Q2.30; norm uT Q16, dip
 * rad Q16; heading disagreement rad Q29 (|d| <= pi < 4); cos, sin of delta / 2 Q30; bias rad/s Q35; gains Q30 from
 * r = round(2^40 / tau_us) times dt (at most 1). Products are exact (32 x 32 -> 64 bit) and each result is
 * rounded to nearest (ties away from zero) once. */
#include "imuq/heading_q16.h"
#include <stddef.h>
#include "fixed.h"
#include "q16_internal.h"
#include "ahrs_core.h"
#include "heading_core.h"

#define ONE30 ((int32_t)1 << 30)
/* mdeg -> rad: x pi / 180000, Q16 and Q29 (exact integer ratios of the rounded constant FX_C(pi / 180000, 40)) */
#define MDEG_RAD_Q40 INT64_C(19188373) /* round(2^40 pi / 180000) */

#if (defined(__ARM_ARCH_6M__) || defined(__AVR__)) && defined(__GNUC__)
__attribute__((noinline)) /* init only: the 64-bit division once (flash) */
#endif
static uint32_t inv_tau(uint32_t tau_us, unsigned q)
{
    return tau_us ? (uint32_t)((((uint64_t)1 << q) + tau_us / 2u) / tau_us) : 0u;
}

void imuq_heading_init_q16(imuq_heading_q16_t *h, const imuq_heading_settings_t *settings)
{
    imuq_heading_settings_t s = settings ? *settings : imuq_heading_settings_default_value;
    imuq_heading_settings_clamp(&s);
    imuq_heading_core_init(&h->core, &s);
    h->r_cur = inv_tau(s.current_tau_us, 40);
    h->r_mag = (uint16_t)inv_tau(s.tau_mag_us, 32); /* tau >= 100 ms: < 2^16 */
    h->r_ref = (uint16_t)inv_tau(s.ref_tau_us, 32);
    /* mdeg/s -> rate25: x pi / 180000 x 2^25 */
    h->turn25 = (int32_t)fx_rshift64((int64_t)s.new_field_rate_mdps * MDEG_RAD_Q40, 15);
    { /* cs, bv, nd, ref, cand: zero as bytes (one loop, flash), then cs = (1, 0): no offset */
        unsigned char *z = (unsigned char *)h + offsetof(imuq_heading_q16_t, cs);
        size_t k;
        for (k = 0; k < sizeof *h - offsetof(imuq_heading_q16_t, cs); k++) z[k] = 0u;
    }
    h->cs[0] = ONE30;
}

/* gain dt / tau in Q30, at most 1 (r = 2^q / tau, q = 40 or 32; 0: no low-pass, gain 1); dt <= 1 s */
static int32_t gain(uint32_t r, unsigned q, uint32_t dt)
{
    const uint64_t k = q == 40u ? fx_umul64(r, dt) >> 10 : fx_umul64(r, dt) >> 2;
    return (r == 0u || k >= (uint64_t)ONE30) ? ONE30 : (int32_t)k;
}

#define PI29 INT64_C(1686629713) /* round(pi 2^29) */

/* an angle (rad Q29, |a| < 3 pi) wrapped to (-pi, pi] */
static int32_t wrap29(int64_t a)
{
    if (a > PI29) a -= 2 * PI29;
    else if (a <= -PI29) a += 2 * PI29;
    return (int32_t)a;
}

/* The 64-bit product and the two common rounded products: in line where the core multiplies 32 x 32 -> 64 in one
 * instruction; on the Cortex-M0 (ARMv6-M: four 16 x 16 products and their carries) calls, ~660 B less code for
 * ~300 more instructions per magnetometer sample (the same functions: the same results). Their shifts stay
 * constants: a 64-bit shift by a variable count is a libgcc call on the M0 (out of line with the count as an
 * argument, fx_mulr and the rounding shift cost ~1,700 instructions more per sample). */
#if defined(__ARM_ARCH_6M__) && defined(__GNUC__)
#define HQ_ARITH static __attribute__((noinline, unused))
#else
#define HQ_ARITH FX_INLINE
#endif
HQ_ARITH int64_t smul64(int32_t a, int32_t b) { return fx_smul64(a, b); }
HQ_ARITH int32_t mulr30(int32_t a, int32_t b) { return fx_mulr(a, b, 30); }
HQ_ARITH int32_t mulr16(int32_t a, int32_t b) { return fx_mulr(a, b, 16); }

/* a + round(k (b - a) / 2^30): a low-pass step (|b - a| < 2^30) */
static int32_t follow(int32_t a, int32_t b, int32_t k) { return a + mulr30(k, b - a); }

/* fx_rshift64(v, s) for a constant s (in line: the same rounding, to nearest, ties away from zero, with shifts by
 * a constant) */
#define RSH64(v, s) rsh64_c((v), UINT64_C(1) << ((s) - 1), (s))
FX_INLINE int64_t rsh64_c(int64_t v, uint64_t half, unsigned s)
{
    const uint64_t m = (fx_uabs64(v) + half) >> s;
    return v < 0 ? -(int64_t)m : (int64_t)m;
}

/* round((a b + c d) / 2^30) of Q30 factors, saturated */
HQ_ARITH int32_t dot2(int32_t a, int32_t b, int32_t c, int32_t d)
{
    return fx_sat32(RSH64(smul64(a, b) + smul64(c, d), 30));
}

/* a hash of the sample's bits (a stuck sensor repeats them exactly) */
static uint16_t bits_hash(imuq_vec3_q16_t m)
{
    const uint32_t x = (uint32_t)m.x, y = (uint32_t)m.y, z = (uint32_t)m.z;
    return (uint16_t)((x * 40503u) ^ (y * 2654435761u) ^ (z * 97u) ^ (z >> 16));
}

/* phase_input: a usable sample (below IMUQ_HEADING_MAG_MAX_UT, not all zero) */
static int phase_input(imuq_vec3_q16_t m)
{
    const uint32_t lim = (uint32_t)IMUQ_HEADING_MAG_MAX_UT << 16;
    if (fx_uabs(m.x) >= lim || fx_uabs(m.y) >= lim || fx_uabs(m.z) >= lim) return 0;
    return m.x != 0 || m.y != 0 || m.z != 0;
}

/* v turned by the unit quaternion q (Q2.30): v + w t + u x t with t = 2 u x v (u = q's vector part); uT Q16 */
static void rotate30(const int32_t q[4], int32_t v[3])
{
    static const unsigned char next[3] = {1, 2, 0}, prev[3] = {2, 0, 1}; /* (i + 1) % 3, (i + 2) % 3: no division */
    int32_t t[3], r[3];
    int i;
    for (i = 0; i < 3; i++) {
        const int j = next[i], k = prev[i];
        t[i] = fx_sat32(RSH64(smul64(q[1 + j], v[k]) - smul64(q[1 + k], v[j]), 29));
    }
    for (i = 0; i < 3; i++) {
        const int j = next[i], k = prev[i];
        r[i] = fx_sat32(v[i] + RSH64(smul64(q[0], t[i]) + smul64(q[1 + j], t[k]) -
                                           smul64(q[1 + k], t[j]), 30));
    }
    for (i = 0; i < 3; i++) v[i] = r[i];
}

/* sqrt(n) to 15 significant bits (relative error < 2^-15): n shifted below 2^32 by an even count, the 32-bit
 * root (floor) shifted back */
static uint32_t sqrt_fast(uint64_t n)
{
    const uint32_t hi = (uint32_t)(n >> 32), lo = (uint32_t)n;
    unsigned s = 0;
    uint32_t m;
    while (s < 32u && (hi >> s) != 0u) s += 2u; /* the least even s with n >> s < 2^32: 32-bit steps only */
    m = s == 0u ? lo : s == 32u ? hi : (lo >> s) | (hi << (32u - s));
    return fx_isqrt32(m) << (s / 2u);
}

#define HALF_PI29 INT32_C(843314857) /* round(pi / 2 x 2^29) */

/* atan2(y, x) in rad Q29, (-pi, pi], error < 6e-5 rad: the ratio of the smaller to the larger magnitude in Q16
 * (both shifted below 2^16 first: one 32-bit division), then atan on [0, 1] by the odd polynomial of Abramowitz
 * and Stegun 4.4.49 (error < 1e-5 rad); (0, 0) gives 0 */
static int32_t atan2_29(int64_t y, int64_t x)
{
    static const int32_t c[5] = {1073597943, -354656388, 193424926, -91410863, 22371518}; /* Q30 */
    uint64_t num = fx_uabs64(y), den = fx_uabs64(x);
    const int swap = num > den;
    int32_t t, t2, p, a;
    int i;
    if (swap) { const uint64_t m = num; num = den; den = m; }
    if (den == 0u) return 0;
    while (den > 0xFFFFFFu) { den >>= 8; num >>= 8; } /* by bytes, then bits: the same total shift */
    while (den > 0xFFFFu) { den >>= 1; num >>= 1; }
    t = (int32_t)(((uint32_t)num << 16) / (uint32_t)den); /* Q16, 0 .. 65536 */
    t2 = mulr16(t, t);
    p = c[4];
    for (i = 3; i >= 0; i--) p = c[i] + mulr16(p, t2);
    a = fx_mulr(t, p, 17); /* Q29 */
    if (swap) a = HALF_PI29 - a;
    if (x < 0) a = (int32_t)(PI29 - a);
    return y < 0 ? -a : a;
}

/* phase_field: the field in the 6-axis earth frame (uT Q16), its norm and dip low-passed */
static void phase_field(imuq_heading_q16_t *h, const imuq_ahrs_q16_t *f, imuq_vec3_q16_t m, uint32_t dt,
                        int32_t e[3])
{
    e[0] = m.x;
    e[1] = m.y;
    e[2] = m.z;
    rotate30(f->gyr.q, e); /* q_acc (x) q_gyr, applied as two turns (no product, no renormalisation) */
    rotate30(f->acc, e);
    {
        const uint64_t h2 = fx_umul64(fx_uabs(e[0]), fx_uabs(e[0])) + fx_umul64(fx_uabs(e[1]), fx_uabs(e[1]));
        const uint32_t hor = sqrt_fast(h2);
        const int32_t norm = (int32_t)sqrt_fast(h2 + fx_umul64(fx_uabs(e[2]), fx_uabs(e[2])));
        const int32_t dip = fx_round32(atan2_29(-(int64_t)e[2], (int64_t)hor), 13);
        if (h->nd[0] == 0) {
            h->nd[0] = norm;
            h->nd[1] = dip;
        } else {
            const int32_t k = gain(h->r_cur, 40u, dt);
            h->nd[0] = follow(h->nd[0], norm, k);
            h->nd[1] = follow(h->nd[1], dip, k);
        }
    }
}

/* the heading disagreement: the field's horizontal direction turned by delta, against north (rad Q29) */
static int32_t disagreement(const imuq_heading_q16_t *h, const int32_t e[3])
{
    const int32_t c = h->cs[0], s = h->cs[1];
    const int32_t cd = dot2(c, c, -s, s), sd = dot2(c, s, s, c); /* cos, sin delta, Q30 */
    /* each |m| < 2^28 (IMUQ_HEADING_MAG_MAX_UT in Q16), so |e| < 2^29 and, |(cd, sd)| being 1, |x|, |y| < 2^30:
     * dot2 never saturates (the same values as the 64-bit sums rounded) */
    const int32_t x = dot2(cd, e[0], -sd, e[1]);
    const int32_t y = dot2(sd, e[0], cd, e[1]);
    return atan2_29(x, y);
}

static int within(const int32_t nd[2], const int32_t r[2], uint32_t pct, int32_t dip_tol)
{
    const uint32_t dn = (uint32_t)fx_uabs64((int64_t)nd[0] - r[0]); /* < 2^32 */
    return r[0] > 0 && fx_umul64(dn, 100u) < fx_umul64(pct, (uint32_t)r[0]) &&
           fx_uabs64((int64_t)nd[1] - r[1]) < (uint32_t)dip_tol;
}

/* phase_test: the state machine's inputs, then its step (psi: the field's heading in the 6-axis frame, Q29) */
static unsigned phase_test(imuq_heading_q16_t *h, const imuq_ahrs_q16_t *f, int32_t dis, int32_t psi, uint32_t dt,
                           uint32_t *fl)
{
    const int32_t dip_tol = (int32_t)h->core.dip_tol13 * 8; /* Q16 */
    const uint32_t hd_tol = (uint32_t)h->core.hd_tol13 << 16; /* Q29 */
    const int in_ref = within(h->nd, h->ref, h->core.norm_tol_pct, dip_tol) &&
                       (!imuq_heading_core_heading_test(&h->core, *fl) || fx_uabs(dis) < hd_tol);
    const int in_cand = within(h->nd, h->cand, h->core.norm_tol_pct, dip_tol) &&
                        fx_uabs(wrap29((int64_t)psi - ((int64_t)h->core.cand_hd13 * 65536))) < 2 * hd_tol &&
                        h->nd[0] >= (int32_t)IMUQ_HEADING_FIELD_MIN_UT * 65536 &&
                        h->nd[0] <= (int32_t)IMUQ_HEADING_FIELD_MAX_UT * 65536;
    /* "turning": |the gyro's low-pass| against the threshold in rad/s Q9 (rate25 rounded; squares < 2^30 and
     * their sum < 2^32 in 32 bits) */
    const uint32_t t9 = (uint32_t)fx_round32(h->turn25, 16);
    uint32_t g2 = 0u;
    int i;
    for (i = 0; i < 3; i++) {
        const uint32_t r9 = fx_uabs(fx_round32(f->rg_y[i], 16));
        g2 += r9 * r9;
    }
    return imuq_heading_core_step(&h->core, in_ref, in_cand, g2 >= t9 * t9, fx_uabs(dis) >= hd_tol / 2u, dt, fl);
}

/* the norm and dip r follow nd with gain k (out of line: avr-gcc 5.4 -Os, the Debian/Arduino AVR compiler, put
 * these four low-pass steps in line into phase_learn with a pointer register clobbered: a load from a wild address
 * on the ATmega, found by the bit-exact run in simavr, tests/avr) */
#if defined(__AVR__) && defined(__GNUC__)
__attribute__((noinline))
#endif
static void follow2(int32_t r[2], const int32_t nd[2], int32_t k)
{
    r[0] = follow(r[0], nd[0], k);
    r[1] = follow(r[1], nd[1], k);
}

/* phase_learn: the reference and the candidate follow the low-passed norm and dip */
static void phase_learn(imuq_heading_q16_t *h, unsigned act, int32_t psi, uint32_t dt)
{
    const int32_t k = gain(h->r_ref, 32u, dt);
    if (act & IMUQ_HEADING_DO_REF) follow2(h->ref, h->nd, k);
    if (act & IMUQ_HEADING_DO_CAND) follow2(h->cand, h->nd, k);
    if (act & IMUQ_HEADING_DO_RESTART) {
        h->cand[0] = h->nd[0];
        h->cand[1] = h->nd[1];
        h->core.cand_hd13 = (int16_t)fx_round32(psi, 16);
    }
    if (act & IMUQ_HEADING_DO_TAKE) {
        h->ref[0] = h->cand[0];
        h->ref[1] = h->cand[1];
    }
}

/* cos and sin of a (rad Q30, |a| <= pi / 2) in Q30: the series to a^3 below 2^-8 (error < 2^-36), else exact */
static void sincos30(int32_t a, int32_t *c, int32_t *s)
{
    if (fx_uabs(a) < ((uint32_t)1 << 22)) {
        const int32_t a2 = mulr30(a, a);
        *c = ONE30 - (a2 + 1) / 2;
        *s = a - mulr30(mulr30(a2, a), 178956971); /* a^3 / 6: 178956971 = round(2^30 / 6) */
    } else {
        int64_t s46, c46;
        imuq_sincos_q46((int64_t)a * 65536, &s46, &c46);
        *s = (int32_t)s46;
        *c = (int32_t)c46;
    }
}

#define BIAS_MAX35 ((int64_t)IMUQ_HEADING_BIAS_MAX_MRADPS * ((int64_t)1 << 35) / 1000)

/* earth "up" in body axes, Q16, to 2^-13: the third row of R(q_acc (x) q_gyr), from their Q14 roundings in
 * 32-bit products (each < 2^28, sums of four < 2^30: a direction to learn along needs no more, and on the M0 it is a
 * tenth of the exact product's cost) */
static void body_up(const imuq_ahrs_q16_t *f, int32_t up[3])
{
    int32_t a[4], g[4], q[4];
    int i;
    for (i = 0; i < 4; i++) {
        a[i] = fx_round32(f->acc[i], 16);
        g[i] = fx_round32(f->gyr.q[i], 16);
    }
    imuq_qmul_i32(a, g, q); /* Q28, exact */
    for (i = 0; i < 4; i++) q[i] = fx_round32(q[i], 14);
    up[0] = fx_round32(2 * (q[1] * q[3] - q[0] * q[2]), 12);
    up[1] = fx_round32(2 * (q[2] * q[3] + q[0] * q[1]), 12);
    up[2] = fx_round32(q[0] * q[0] - q[1] * q[1] - q[2] * q[2] + q[3] * q[3], 12);
}

/* the drift of the 6-axis heading over dt (rad Q29): the bias vector learnt from kdis (k dis, Q29) along the body's
 * "up", then (up . bv) dt */
static int32_t drift(imuq_heading_q16_t *h, const imuq_ahrs_q16_t *f, int32_t kdis, uint32_t dt, int learn)
{
    int32_t up[3];
    int64_t rate = 0;
    /* kdis up / (16 tau_mag): 1 / tau_mag per s in Q24 (r_mag = 2^32 / tau_us: < 2^28) */
    const int32_t kp24 = learn ? (int32_t)((fx_umul64(h->r_mag, 1000000u) + 128u) >> 8) : 0;
    int i;
    body_up(f, up);
    for (i = 0; i < 3; i++) {
        if (learn) {
            const int32_t d29 = mulr16(kdis, up[i]);
            int64_t b = h->bv[i] + RSH64(smul64(d29, kp24), 22); /* Q29 x Q24 / 16 -> Q35 */
            if (b > BIAS_MAX35) b = BIAS_MAX35;
            if (b < -BIAS_MAX35) b = -BIAS_MAX35;
            h->bv[i] = (int32_t)b;
        }
        rate += smul64(h->bv[i], up[i]); /* Q51 */
    }
    {
        /* rad/s Q33 (|up . bv| <= 0.05 sqrt 3: < 2^30), times dt (us, <= 10^6): < 2^50; / 10^6 / 2^4 -> Q29 as
         * (x / 2^20) x round(2^45 / 10^6) / 2^29 (no 64-bit division) */
        const int32_t rate33 = (int32_t)RSH64(rate, 18);
        const int32_t y = (int32_t)RSH64(smul64(rate33, (int32_t)dt), 20);
        return fx_mulr(y, 35184372, 29);
    }
}

/* phase_correct: delta follows the disagreement and the learnt drift (held while disturbed; at least 1 / n in the
 * fast start) */
static void phase_correct(imuq_heading_q16_t *h, const imuq_ahrs_q16_t *f, int32_t dis, uint32_t dt, uint32_t *fl)
{
    const int32_t km = gain(h->r_mag, 32u, dt);
    int32_t k = !(*fl & IMUQ_HEADING_FLAG_DISTURBED) ? km : ((*fl & IMUQ_HEADING_FLAG_VALID) ? 0 : km / 2);
    if (h->core.start_n) {
        const int32_t ki = (int32_t)((uint32_t)ONE30 / h->core.start_n);
        if (k < ki) k = ki;
        h->core.start_n = (ki <= km || h->core.start_n == UINT16_MAX) ? 0u : (uint16_t)(h->core.start_n + 1u);
    }
    {
        int32_t step = k > 0 ? mulr30(k, dis) : 0; /* rad Q29 */
        if ((*fl & IMUQ_HEADING_FLAG_VALID) && !(*fl & IMUQ_HEADING_FLAG_DISTURBED)) {
            step += drift(h, f, step, dt, h->core.start_n == 0u);
        }
        if (step != 0) {
            int32_t ca, sa, c, s, n;
            sincos30(step, &ca, &sa); /* step / 2 in Q30 = step in Q29 */
            c = dot2(h->cs[0], ca, -h->cs[1], sa);
            s = dot2(h->cs[1], ca, h->cs[0], sa);
            n = ONE30 + ONE30 / 2 - (dot2(c, c, s, s) + 1) / 2; /* one Newton step to |cs| = 1 */
            h->cs[0] = mulr30(c, n);
            h->cs[1] = mulr30(s, n);
        }
    }
    if (fx_uabs(dis) < ((uint32_t)h->core.hd_tol13 << 15)) *fl &= ~(uint32_t)IMUQ_HEADING_REACQUIRE;
}

uint32_t imuq_heading_update_q16(imuq_heading_q16_t *h, const imuq_ahrs_q16_t *f, imuq_vec3_q16_t mag_ut,
                                 uint32_t dt_us)
{
    uint32_t fl = h->core.flags & (IMUQ_HEADING_FLAG_VALID | IMUQ_HEADING_FLAG_DISTURBED | IMUQ_HEADING_REACQUIRE);
    if (!phase_input(mag_ut) || !(f->core.flags & IMUQ_AHRS_FLAG_INITIALISED) ||
        imuq_heading_core_stuck(&h->core, bits_hash(mag_ut))) {
        return imuq_heading_core_skip(&h->core, dt_us);
    }
    {
        int32_t e[3];
        const uint32_t dt = imuq_heading_core_dt(&h->core, dt_us, &fl);
        phase_field(h, f, mag_ut, dt, e);
        {
            const int32_t dis = disagreement(h, e);
            const int32_t psi = atan2_29(e[0], e[1]); /* the field's heading in the 6-axis frame */
            const unsigned act = phase_test(h, f, dis, psi, dt, &fl);
            phase_learn(h, act, psi, dt);
            phase_correct(h, f, dis, dt, &fl);
        }
    }
    h->core.flags = (uint16_t)fl;
    return fl & IMUQ_HEADING_PUBLIC;
}

void imuq_heading_get_quat_q30_q16(const imuq_heading_q16_t *h, const imuq_ahrs_q16_t *f, int32_t r[4])
{
    int32_t q[4];
    const int32_t c = h->cs[0], s = h->cs[1];
    imuq_ahrs_get_quat_q30_q16(f, q);
    r[0] = dot2(c, q[0], -s, q[3]);
    r[1] = dot2(c, q[1], -s, q[2]);
    r[2] = dot2(c, q[2], s, q[1]);
    r[3] = dot2(c, q[3], s, q[0]);
}

imuq_quat_q16_t imuq_heading_get_quat_q16(const imuq_heading_q16_t *h, const imuq_ahrs_q16_t *f)
{
    int32_t q[4];
    imuq_quat_q16_t r;
    imuq_heading_get_quat_q30_q16(h, f, q);
    r.w = fx_round32(q[0], 14);
    r.x = fx_round32(q[1], 14);
    r.y = fx_round32(q[2], 14);
    r.z = fx_round32(q[3], 14);
    return r;
}

imuq_q16_t imuq_heading_get_offset_q16(const imuq_heading_q16_t *h)
{
    /* delta = 2 atan2(sin, cos) of delta / 2, wrapped (cs may hold -(cos, sin): the same turn) */
    const int32_t half = atan2_29(h->cs[1], h->cs[0]);
    return fx_round32(wrap29(2 * (int64_t)half), 13);
}

imuq_vec3_q16_t imuq_heading_get_field_q16(const imuq_heading_q16_t *h)
{
    imuq_vec3_q16_t v;
    v.x = h->ref[0];
    v.y = h->ref[1];
    v.z = 0;
    return v;
}

uint32_t imuq_heading_get_flags_q16(const imuq_heading_q16_t *h) { return h->core.flags & IMUQ_HEADING_PUBLIC; }

size_t imuq_heading_state_size_q16(void) { return sizeof(imuq_heading_q16_t); }

static void run_out(imuq_heading_q16_t *h, const imuq_ahrs_q16_t *f, size_t i, uint32_t fl, int32_t *out_q16,
                    uint32_t *out_flags, uint32_t *out_hflags)
{
    if (out_q16) {
        const imuq_quat_q16_t q = imuq_heading_get_quat_q16(h, f);
        out_q16[4 * i] = q.w; out_q16[4 * i + 1] = q.x; out_q16[4 * i + 2] = q.y; out_q16[4 * i + 3] = q.z;
    }
    if (out_flags) out_flags[i] = fl;
    if (out_hflags) out_hflags[i] = h->core.flags & IMUQ_HEADING_PUBLIC;
}

static uint32_t run_mag(imuq_heading_q16_t *h, const imuq_ahrs_q16_t *f, const int32_t *mag, const uint8_t *mag_ok,
                        size_t i, uint32_t mdt)
{
    if (!mag_ok || mag_ok[i]) {
        imuq_vec3_q16_t m;
        m.x = mag[3 * i]; m.y = mag[3 * i + 1]; m.z = mag[3 * i + 2];
        (void)imuq_heading_update_q16(h, f, m, mdt);
        return 0u;
    }
    return mdt;
}

size_t imuq_heading_run_q16(imuq_ahrs_q16_t *f, imuq_heading_q16_t *h, const int32_t *in, const uint32_t *dt_us,
                            const int32_t *mag, const uint8_t *mag_ok, size_t n, int32_t *out_q16,
                            uint32_t *out_flags, uint32_t *out_hflags)
{
    uint32_t mdt = 0u;
    for (size_t i = 0; i < n; i++) {
        imuq_rate25_t g;
        imuq_vec3_q16_t a;
        uint32_t fl;
        g.x = in[6 * i]; g.y = in[6 * i + 1]; g.z = in[6 * i + 2];
        a.x = in[6 * i + 3]; a.y = in[6 * i + 4]; a.z = in[6 * i + 5];
        fl = imuq_ahrs_update_q16(f, g, a, dt_us[i]);
        mdt = run_mag(h, f, mag, mag_ok, i, fx_add_sat32(mdt, dt_us[i]));
        run_out(h, f, i, fl, out_q16, out_flags, out_hflags);
    }
    return n;
}

size_t imuq_heading_run_raw_q16(imuq_ahrs_q16_t *f, imuq_heading_q16_t *h, const int16_t *raw,
                                const uint32_t *dt_us, const int32_t *mag, const uint8_t *mag_ok, size_t n,
                                int32_t *out_q16, uint32_t *out_flags, uint32_t *out_hflags)
{
    uint32_t mdt = 0u;
    for (size_t i = 0; i < n; i++) {
        const uint32_t fl = imuq_ahrs_update_raw_q16(f, imuq_raw_from_counts(&raw[6 * i]), dt_us[i]);
        mdt = run_mag(h, f, mag, mag_ok, i, fx_add_sat32(mdt, dt_us[i]));
        run_out(h, f, i, fl, out_q16, out_flags, out_hflags);
    }
    return n;
}
