/* 6-axis attitude filter, float path: the phases of ahrs_q16.c in float (same steps, same formulas). */
#include "imuq/ahrs_f32.h"
#include "imuq/quat_f32.h"
#include "ahrs_core.h"
#include "fixed.h"
#include "f32_internal.h"
#include <math.h>
#include <stddef.h>

/* the deferred steps' short loops unrolled on an FPU (-Os keeps them, and their index arithmetic costs as much
 * as their bodies); the same operations in the same order */
#if !IMUQ_F32_SOFT && defined(__GNUC__) && !defined(__clang__) && __GNUC__ >= 8
#define UNROLL _Pragma("GCC unroll 9")
#else
#define UNROLL
#endif

#define SQRT2F 1.41421356f
#define DEG2RAD 0.0174532925f
#define K_MAX 0.5f           /* largest inclination low-pass factor (stability of the state-variable filter) */
#define U_MAX 32.0f          /* regressor rate clamp, rad/s (as ahrs_q16.c) */
#define SMALL_TURN 0.0009765625f /* 2^-10 rad: below it the correction takes the small-turn form */

/* The covariance is block diagonal (bias, scale), as in ahrs_q16.c: p[PIDX[i][j]] for i, j in one block */
static const unsigned char PIDX[6][6] = {{0, 1, 2, 0, 0, 0}, {1, 3, 4, 0, 0, 0}, {2, 4, 5, 0, 0, 0},
                                         {0, 0, 0, 6, 7, 8}, {0, 0, 0, 7, 9, 10}, {0, 0, 0, 8, 10, 11}};

static float clampf(float v, float lo, float hi) { return !(v >= lo) ? lo : (v > hi ? hi : v); }
static float sq(float v) { return v * v; }
/* State-variable low-pass (2nd order, damping 1/sqrt 2: Butterworth-like): v += k (x - y) - sqrt2 k v; y += k v */
static void svf(float *v, float *y, float x, float k)
{
    *v += k * (x - *y) - SQRT2F * k * *v;
    *y += k * *v;
}
static float lp_k(float w, uint32_t t_us) { float k = w * (float)t_us * 1e-6f; return k > K_MAX ? K_MAX : k; }

#if IMUQ_F32_SOFT
/* R(q) (body -> frame of q), row-major */
static void rot_f32(imuq_quat_f32_t q, float r[9])
{
    float w = q.w, x = q.x, y = q.y, z = q.z;
    r[0] = 1.0f - 2.0f * (y * y + z * z); r[1] = 2.0f * (x * y - w * z); r[2] = 2.0f * (x * z + w * y);
    r[3] = 2.0f * (x * y + w * z); r[4] = 1.0f - 2.0f * (x * x + z * z); r[5] = 2.0f * (y * z - w * x);
    r[6] = 2.0f * (x * z - w * y); r[7] = 2.0f * (y * z + w * x); r[8] = 1.0f - 2.0f * (x * x + y * y);
}
#else
/* on an FPU row i of R(q) alone (rot_f32's entries, the same operations) */
static void rot_row(imuq_quat_f32_t q, int i, float r[3])
{
    float w = q.w, x = q.x, y = q.y, z = q.z;
    if (i == 0) { r[0] = 1.0f - 2.0f * (y * y + z * z); r[1] = 2.0f * (x * y - w * z); r[2] = 2.0f * (x * z + w * y); }
    else if (i == 1) { r[0] = 2.0f * (x * y + w * z); r[1] = 1.0f - 2.0f * (x * x + z * z); r[2] = 2.0f * (y * z - w * x); }
    else { r[0] = 2.0f * (x * z - w * y); r[1] = 2.0f * (y * z + w * x); r[2] = 1.0f - 2.0f * (x * x + y * y); }
}
#endif

static float rinv_of(const float v[3])
{
    float n2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
    return n2 >= 0.25f ? 1.0f / IMUQ_SQRTF(n2) : 0.0f; /* as ahrs_q16.c: only for |v| >= 1/2 g */
}

static void sums_reset_sub(imuq_ahrs_f32_t *f)
{
    int i;
    UNROLL for (i = 0; i < 3; i++) f->ai_sum[i] = f->g_sum[i] = f->a_sum[i] = 0.0f;
}
static void sums_reset_est(imuq_ahrs_f32_t *f)
{
    int i;
    UNROLL for (i = 0; i < 9; i++) f->gsum[i] = f->usum[i] = 0.0f;
    UNROLL for (i = 0; i < 3; i++) f->phi[i] = 0.0f;
}

void imuq_ahrs_init_f32(imuq_ahrs_f32_t *f, const imuq_ahrs_settings_t *sp)
{
    const imuq_quat_f32_t id = {1.0f, 0.0f, 0.0f, 0.0f};
    imuq_ahrs_settings_t s = sp != NULL ? *sp : imuq_ahrs_settings_default_value;
    float sm, sr, sw;
    int i;
    imuq_ahrs_settings_clamp(&s);
    imuq_ahrs_core_reset(&f->core, &s);
    f->gyro_fs = imuq_gyro_to_rads_f32(32767, s.gyro_range);
    f->gyro_k = imuq_gyro_to_rads_f32(1, s.gyro_range); /* the conversion's factor itself (1 x it, exact) */
    f->accel_k = 1.0f / (float)imuq_accel_lsb_per_g(s.accel_range); /* a power of 2: exact */
    f->w_acc = SQRT2F / ((float)s.tau_acc_us * 1e-6f);
    f->w_rest = SQRT2F / ((float)s.tau_rest_us * 1e-6f);
    f->w_mot = f->w_acc;
    f->k_rf = 1.0f / (float)s.rest_filter_us;
    f->k_l = 1.0f / (float)s.tau_acc_us;
    f->rest_g2 = sq((float)s.rest_gyro_mdps * 1e-3f * DEG2RAD);
    f->rest_a2 = sq((float)s.rest_accel_mg * 1e-3f);
    f->sb0 = (float)s.bias_sigma_init_mdps * 1e-3f * DEG2RAD;
    sm = (float)s.bias_sigma_motion_mdps * 1e-3f * DEG2RAD;
    sr = (float)s.bias_sigma_rest_mdps * 1e-3f * DEG2RAD;
    sw = (float)s.bias_walk_mdps * 1e-3f * DEG2RAD;
    f->pb0 = f->sb0 * f->sb0;
    f->w_l = SQRT2F * IMUQ_SQRTF(f->sb0 / ((float)IMUQ_AHRS_MOTION_TIME_US * 1e-6f));
    f->ps0 = sq((float)s.scale_sigma_init_ppm * 1e-6f);
    f->vb = sw * sw * 0.01f;
    f->vs = sq((float)s.scale_walk_ppm * 1e-6f) * 0.01f;
    f->sm2 = sm * sm;
    f->sr2 = sr * sr;
    f->wm = f->sm2 * f->sm2 / f->vb;
    f->wr = f->sr2 * f->sr2 / f->vb;
    f->clip = (float)s.motion_clip_mdps * 1e-3f * DEG2RAD;
    f->bmax = (float)s.bias_max_mdps * 1e-3f * DEG2RAD;
    f->smax = (float)s.scale_max_ppm * 1e-6f;
    imuq_integrate_init_f32(&f->gyr, id);
    f->acc = id;
    for (i = 0; i < 3; i++) {
        f->lp_v[i] = f->lp_y[i] = f->lp_c[i] = 0.0f;
        f->rg_y[i] = f->ra_y[i] = 0.0f;
        f->accel_g[i] = 0.0f;
        f->cal_sum[i] = 0.0f;
    }
    f->rinv = 0.0f;
    f->ms_g = f->ms_a = f->ms_l = 0.0f;
    for (i = 0; i < 6; i++) f->x[i] = 0.0f;
    for (i = 0; i < 12; i++) f->p[i] = 0.0f;
    for (i = 0; i < 6; i++) f->p[PIDX[i][i]] = i < 3 ? f->pb0 : f->ps0;
    for (i = 0; i < 14; i++) f->h_v[i] = f->h_y[i] = 0.0f;
    for (i = 0; i < 6; i++) f->sc[i] = 0.0f;
    f->sc_e = f->sc_s = 0.0f;
    sums_reset_sub(f);
    sums_reset_est(f);
    f->cal_moved = 0;
}

/* ---- phases (the same in ahrs_q16.c) ---- */

/* (on an FPU out of line: the sample's values stay in registers on the usual path) */
#if IMUQ_F32_SOFT
#define INIT_PHASE static
#else
#define INIT_PHASE PHASE
#endif

/* First usable accelerometer sample: attitude with that "up" (shortest rotation to earth z, heading 0); the
 * low-passes start from this sample. */
INIT_PHASE void phase_initialise(imuq_ahrs_f32_t *f, const float g[3], const float a[3])
{
    const imuq_quat_f32_t id = {1.0f, 0.0f, 0.0f, 0.0f};
    float n = IMUQ_SQRTF(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]), r;
    imuq_quat_f32_t q;
    int i;
    q.w = n + a[2]; q.x = a[1]; q.y = -a[0]; q.z = 0.0f;
    if (q.w <= 0.0f && q.x == 0.0f && q.y == 0.0f) { q.w = 0.0f; q.x = 1.0f; } /* upside down: 180 deg about x */
    r = 1.0f / IMUQ_SQRTF(q.w * q.w + q.x * q.x + q.y * q.y);
    q.w *= r; q.x *= r; q.y *= r;
    f->acc = q;
    imuq_integrate_init_f32(&f->gyr, id);
    for (i = 0; i < 3; i++) {
        f->lp_y[i] = a[i]; f->lp_v[i] = 0.0f; f->lp_c[i] = 0.0f;
        f->rg_y[i] = g[i];
        f->ra_y[i] = a[i];
    }
    f->rinv = rinv_of(f->lp_y);
    f->ms_g = f->ms_a = f->ms_l = 0.0f;
    sums_reset_sub(f);
    sums_reset_est(f);
}

/* The per-sample path: in line on an FPU (HOT: one frame, the sample's values in registers), as before without one
 * (every operation is a call there, and code size counts: HOT_PHASE stays a PHASE, out of line) */
#if IMUQ_F32_SOFT || !defined(__GNUC__)
#define HOT static
#define HOT_PHASE PHASE
#else
#define HOT static inline __attribute__((always_inline))
#define HOT_PHASE HOT
#endif
/* the entries on an FPU: every call in them in line but the phases' (PHASE: noinline) and other files' (the
 * per-sample helpers of ahrs_core.h and f32_internal.h too, which -Os calls once there are two entries) */
#if IMUQ_F32_SOFT || !defined(__GNUC__)
#define ENTRY
#else
#define ENTRY __attribute__((flatten))
#endif

/* u clamped to +-U_MAX (a NaN to -U_MAX); on an FPU one comparison when it is in range (the usual case) */
#if IMUQ_F32_SOFT
#define clamp_u(v) clampf((v), -U_MAX, U_MAX)
#else
HOT float clamp_u(float v) { return IMUQ_FABSF(v) <= U_MAX ? v : clampf(v, -U_MAX, U_MAX); }
#endif

/* The per-sample state in runs of consecutive floats: ldmN loads N of them, p[0..N-1], into v[0..N-1], stmN stores
 * them. On an FPU with GCC (hard float) through consecutive registers, one VLDM (VSTM) instead of a VLDR (VSTR)
 * each, which -Os keeps apart (ldm6 through s0-s5, ldm8 / stm8 s16-s23, ldm9 / stm9 s0-s8; bound at the
 * instruction only, the compiler moves the values where it needs them); elsewhere plain copies. Only the moves
 * change, not one operation: the same results. */
#if !IMUQ_F32_SOFT && defined(__GNUC__) && !defined(__clang__) && defined(__ARM_FP) && !defined(__SOFTFP__)
#define VFP_INLINE static inline __attribute__((always_inline))
VFP_INLINE void ldm6(const float *p, float *v)
{
    register float r0 __asm__("s0"), r1 __asm__("s1"), r2 __asm__("s2"), r3 __asm__("s3"), r4 __asm__("s4"),
        r5 __asm__("s5");
    __asm__("vldmia %6, {s0-s5}"
            : "=t"(r0), "=t"(r1), "=t"(r2), "=t"(r3), "=t"(r4), "=t"(r5)
            : "r"(p), "m"(*(const float(*)[6])p));
    v[0] = r0; v[1] = r1; v[2] = r2; v[3] = r3; v[4] = r4; v[5] = r5;
}
VFP_INLINE void ldm8(const float *p, float *v)
{
    register float r0 __asm__("s16"), r1 __asm__("s17"), r2 __asm__("s18"), r3 __asm__("s19"), r4 __asm__("s20"),
        r5 __asm__("s21"), r6 __asm__("s22"), r7 __asm__("s23");
    __asm__("vldmia %8, {s16-s23}"
            : "=t"(r0), "=t"(r1), "=t"(r2), "=t"(r3), "=t"(r4), "=t"(r5), "=t"(r6), "=t"(r7)
            : "r"(p), "m"(*(const float(*)[8])p));
    v[0] = r0; v[1] = r1; v[2] = r2; v[3] = r3; v[4] = r4; v[5] = r5; v[6] = r6; v[7] = r7;
}
VFP_INLINE void stm8(float *p, const float *v)
{
    register float r0 __asm__("s16") = v[0], r1 __asm__("s17") = v[1], r2 __asm__("s18") = v[2],
        r3 __asm__("s19") = v[3], r4 __asm__("s20") = v[4], r5 __asm__("s21") = v[5], r6 __asm__("s22") = v[6],
        r7 __asm__("s23") = v[7];
    __asm__ __volatile__("vstmia %9, {s16-s23}"
                         : "=m"(*(float(*)[8])p)
                         : "t"(r0), "t"(r1), "t"(r2), "t"(r3), "t"(r4), "t"(r5), "t"(r6), "t"(r7), "r"(p));
}
VFP_INLINE void ldm9(const float *p, float *v)
{
    register float r0 __asm__("s0"), r1 __asm__("s1"), r2 __asm__("s2"), r3 __asm__("s3"), r4 __asm__("s4"),
        r5 __asm__("s5"), r6 __asm__("s6"), r7 __asm__("s7"), r8 __asm__("s8");
    __asm__("vldmia %9, {s0-s8}"
            : "=t"(r0), "=t"(r1), "=t"(r2), "=t"(r3), "=t"(r4), "=t"(r5), "=t"(r6), "=t"(r7), "=t"(r8)
            : "r"(p), "m"(*(const float(*)[9])p));
    v[0] = r0; v[1] = r1; v[2] = r2; v[3] = r3; v[4] = r4; v[5] = r5; v[6] = r6; v[7] = r7; v[8] = r8;
}
VFP_INLINE void stm9(float *p, const float *v)
{
    register float r0 __asm__("s0") = v[0], r1 __asm__("s1") = v[1], r2 __asm__("s2") = v[2],
        r3 __asm__("s3") = v[3], r4 __asm__("s4") = v[4], r5 __asm__("s5") = v[5], r6 __asm__("s6") = v[6],
        r7 __asm__("s7") = v[7], r8 __asm__("s8") = v[8];
    __asm__ __volatile__("vstmia %10, {s0-s8}"
                         : "=m"(*(float(*)[9])p)
                         : "t"(r0), "t"(r1), "t"(r2), "t"(r3), "t"(r4), "t"(r5), "t"(r6), "t"(r7), "t"(r8), "r"(p));
}
#undef VFP_INLINE
#define VFP_LDM 1
/* the runs they move: q_gyr and its compensation; the inclination block's ai_sum, g_sum, a_sum */
typedef char imuq_ahrs_f32_runs_check[offsetof(imuq_integrate_f32_t, c) == 4 * sizeof(float) &&
                                      offsetof(imuq_ahrs_f32_t, g_sum) - offsetof(imuq_ahrs_f32_t, ai_sum) ==
                                          3 * sizeof(float) &&
                                      offsetof(imuq_ahrs_f32_t, a_sum) - offsetof(imuq_ahrs_f32_t, ai_sum) ==
                                          6 * sizeof(float) ? 1 : -1];
#else /* (p an array of 6 or 9) */
#define VFP_LDM 0
static inline void ldm_n(const float *p, float *v, int n) { int i; for (i = 0; i < n; i++) v[i] = p[i]; }
#define ldm6(p, v) ldm_n((p), (v), 6)
#define ldm9(p, v) ldm_n((p), (v), 9)
#define stm9(p, v) ldm_n((v), (p), 9)
#endif
/* the strapdown's q_gyr and compensation: *to = *from */
static inline void gyr_get(const imuq_integrate_f32_t *from, imuq_integrate_f32_t *to)
{
#if VFP_LDM
    float v[8];
    ldm8(&from->q.w, v);
    to->q.w = v[0]; to->q.x = v[1]; to->q.y = v[2]; to->q.z = v[3];
    to->c[0] = v[4]; to->c[1] = v[5]; to->c[2] = v[6]; to->c[3] = v[7];
#else
    *to = *from;
#endif
}
static inline void gyr_put(imuq_integrate_f32_t *to, const imuq_integrate_f32_t *from)
{
#if VFP_LDM
    float v[8];
    v[0] = from->q.w; v[1] = from->q.x; v[2] = from->q.y; v[3] = from->q.z;
    v[4] = from->c[0]; v[5] = from->c[1]; v[6] = from->c[2]; v[7] = from->c[3];
    stm8(&to->q.w, v);
#else
    *to = *from;
#endif
}
/* the inclination block's sums: v = ai_sum, g_sum, a_sum, and back */
static inline void isum_get(const imuq_ahrs_f32_t *f, float v[9])
{
#if VFP_LDM
    ldm9(f->ai_sum, v);
#else
    int i;
    for (i = 0; i < 3; i++) { v[i] = f->ai_sum[i]; v[3 + i] = f->g_sum[i]; v[6 + i] = f->a_sum[i]; }
#endif
}
static inline void isum_put(imuq_ahrs_f32_t *f, const float v[9])
{
#if VFP_LDM
    stm9(f->ai_sum, v);
#else
    int i;
    for (i = 0; i < 3; i++) { f->ai_sum[i] = v[i]; f->g_sum[i] = v[3 + i]; f->a_sum[i] = v[6 + i]; }
#endif
}

/* Strapdown (per sample): q_gyr carried by the corrected rate (1 + scale) (gyro - bias) over dt; u = gyro - bias
 * (clamped) for the regressor. */
#if IMUQ_F32_SOFT
HOT_PHASE void phase_strapdown(imuq_ahrs_f32_t *f, const float g[3], uint32_t dt_us, float u[3])
{
    imuq_vec3_f32_t w;
    float u0 = g[0] - f->x[0], u1 = g[1] - f->x[1], u2 = g[2] - f->x[2];
    w.x = (1.0f + f->x[3]) * u0;
    w.y = (1.0f + f->x[4]) * u1;
    w.z = (1.0f + f->x[5]) * u2;
    u[0] = clamp_u(u0);
    u[1] = clamp_u(u1);
    u[2] = clamp_u(u2);
    /* imuq_integrate_step_f32(&f->gyr, w, dt_us) in line: a rate that is not finite (x - x not 0) or dt = 0 is
     * not integrated; dt_us <= dt_max_us <= IMUQ_INTEGRATE_F32_MAX_DT_US; the same steps */
    if (!((w.x - w.x) + (w.y - w.y) + (w.z - w.z) == 0.0f)) return;
    while (dt_us > 0) {
        uint32_t st = dt_us > IMUQ_INTEGRATE_F32_MAX_STEP_US ? IMUQ_INTEGRATE_F32_MAX_STEP_US : dt_us;
        imuq_integrate_once_f32(&f->gyr, w.x, w.y, w.z, st);
        dt_us -= st;
    }
}
#else
/* on an FPU (dt_us > 0) the same, q_gyr (and its compensation) in a local copy that stays in registers (ldm6,
 * gyr_get / gyr_put: runs of the state at once): the sums take q_gyr from *q without loading it again; u clamped
 * with one test when |u0| + |u1| + |u2| <= U_MAX (the usual case: the rounded sum is at least each term, so each
 * is in range and finite) */
HOT void phase_strapdown(imuq_ahrs_f32_t *f, const float g[3], uint32_t dt_us, float u[3], imuq_quat_f32_t *q)
{
    imuq_vec3_f32_t w;
    imuq_integrate_f32_t gs;
    float x[6], u0, u1, u2;
    ldm6(f->x, x);
    u0 = g[0] - x[0]; u1 = g[1] - x[1]; u2 = g[2] - x[2]; /* written out: -Os keeps loops */
    w.x = (1.0f + x[3]) * u0;
    w.y = (1.0f + x[4]) * u1;
    w.z = (1.0f + x[5]) * u2;
    gyr_get(&f->gyr, &gs);
    if (IMUQ_FABSF(u0) + IMUQ_FABSF(u1) + IMUQ_FABSF(u2) <= U_MAX) {
        u[0] = u0; u[1] = u1; u[2] = u2;
    } else {
        u[0] = clamp_u(u0);
        u[1] = clamp_u(u1);
        u[2] = clamp_u(u2);
    }
    /* imuq_integrate_step_f32(&f->gyr, w, dt_us) in line, as above (dt_us > 0 here: one test fewer per sample) */
    if ((w.x - w.x) + (w.y - w.y) + (w.z - w.z) == 0.0f) {
        do {
            uint32_t st = dt_us > IMUQ_INTEGRATE_F32_MAX_STEP_US ? IMUQ_INTEGRATE_F32_MAX_STEP_US : dt_us;
            imuq_integrate_once_f32(&gs, w.x, w.y, w.z, st);
            dt_us -= st;
        } while (dt_us > 0);
        gyr_put(&f->gyr, &gs);
    }
    *q = gs.q;
}
#endif

/* Sums (per sample): the accelerometer in the quasi-inertial frame, gyro and accelerometer and their squared
 * deviation from the rest low-passes (inclination block); R_gyr and R_gyr diag(u) (estimator block). */
#if IMUQ_F32_SOFT
/* without an FPU every operation is a call: the loops (the same operations in the same order, so the same
 * results) are as fast as written-out sums and a fraction of their code (the Uno sketch must fit 32 KB) */
static void phase_accumulate(imuq_ahrs_f32_t *f, const float g[3], const float a[3], int accel_ok,
                             const float u[3])
{
    float rg[9];
    int i, j;
    rot_f32(f->gyr.q, rg);
    for (i = 0; i < 3; i++) f->g_sum[i] += g[i];
    if (accel_ok) for (i = 0; i < 3; i++) f->a_sum[i] += a[i];
    for (i = 0; i < 3; i++) {
        for (j = 0; j < 3; j++) {
            f->gsum[3 * i + j] += rg[3 * i + j];
            f->usum[3 * i + j] += rg[3 * i + j] * u[j];
        }
        if (accel_ok) f->ai_sum[i] += rg[3 * i] * a[0] + rg[3 * i + 1] * a[1] + rg[3 * i + 2] * a[2];
    }
}
#else
/* R_gyr (rot_f32's entries) into the sums, each run of them loaded and stored at once (ldm9 / stm9): gsum, usum,
 * then ai_sum, g_sum, a_sum (stored unchanged without a usable accelerometer); each sum takes the same
 * operations in the same order. The loops unrolled (UNROLL): the arrays stay in registers. */
HOT void phase_accumulate(imuq_ahrs_f32_t *f, const float g[3], const float a[3], int accel_ok,
                          const float u[3], imuq_quat_f32_t q)
{
    const float w = q.w, x = q.x, y = q.y, z = q.z; /* R(q_gyr) as rot_f32 */
    const float a0 = a[0], a1 = a[1], a2 = a[2], u0 = u[0], u1 = u[1], u2 = u[2];
    float r[9], t[9];
    int i;
    r[0] = 1.0f - 2.0f * (y * y + z * z); r[1] = 2.0f * (x * y - w * z); r[2] = 2.0f * (x * z + w * y);
    r[3] = 2.0f * (x * y + w * z); r[4] = 1.0f - 2.0f * (x * x + z * z); r[5] = 2.0f * (y * z - w * x);
    r[6] = 2.0f * (x * z - w * y); r[7] = 2.0f * (y * z + w * x); r[8] = 1.0f - 2.0f * (x * x + y * y);
    ldm9(f->gsum, t);
    UNROLL for (i = 0; i < 9; i++) t[i] += r[i];
    stm9(f->gsum, t);
    ldm9(f->usum, t);
    UNROLL for (i = 0; i < 9; i += 3) { t[i] += r[i] * u0; t[i + 1] += r[i + 1] * u1; t[i + 2] += r[i + 2] * u2; }
    stm9(f->usum, t);
    isum_get(f, t); /* ai_sum, g_sum, a_sum */
    t[3] += g[0]; t[4] += g[1]; t[5] += g[2];
    if (accel_ok) {
        t[6] += a0; t[7] += a1; t[8] += a2;
        UNROLL for (i = 0; i < 3; i++) t[i] += r[3 * i] * a0 + r[3 * i + 1] * a1 + r[3 * i + 2] * a2;
    }
    isum_put(f, t);
}
#endif

/* Rest (per inclination block): the low-passes follow the block's means (first order, rest_filter_us), the
 * mean squares the squared deviation of the block's mean from them (motion of frequencies above the block rate
 * averages out: a vibrating, still device is at rest); a block is still when every sample had a usable
 * accelerometer, nothing saturated and both mean squares are below their thresholds. */
PHASE uint32_t phase_rest(imuq_ahrs_f32_t *f, uint32_t fl)
{
    uint32_t t = f->core.sub_time, n = f->core.sub_n, na = f->core.sub_na;
    float k = clampf((float)t * f->k_rf, 0.0f, 1.0f), inv = 1.0f / (float)n;
    int i, still, seed = f->core.rest_seed;
    float dg = 0.0f, da = 0.0f;
    f->core.rest_seed = 0;
    UNROLL for (i = 0; i < 3; i++) {
        float m = f->g_sum[i] * inv;
        if (seed) f->rg_y[i] = m;
        float d = m - f->rg_y[i];
        dg += d * d;
        f->rg_y[i] += k * d;
    }
    f->ms_g = seed ? 0.0f : f->ms_g + k * (dg - f->ms_g);
    if (na > 0) {
        float ia = 1.0f / (float)na;
        UNROLL for (i = 0; i < 3; i++) {
            float m = f->a_sum[i] * ia;
            if (seed) f->ra_y[i] = m;
            float d = m - f->ra_y[i];
            da += d * d;
            f->ra_y[i] += k * d;
        }
        f->ms_a = seed ? 0.0f : f->ms_a + k * (da - f->ms_a);
    }
    still = na == n && !(f->core.sub_flags & IMUQ_AHRS_FLAG_GYRO_SATURATED) && f->ms_g < f->rest_g2 &&
            f->ms_a < f->rest_a2;
    if ((fl & IMUQ_AHRS_FLAG_CALIBRATING) && !still) f->cal_moved = 1;
    return imuq_ahrs_core_rest(&f->core, fl, still, t);
}

/* Linear-acceleration level (per inclination block, before the low-pass): the squared horizontal part (off z_I)
 * of the block's inertial-frame accelerometer ai minus the low-pass y, components clamped to 1/2 g, into a
 * first-order low-pass over tau_acc (the running mean of the blocks so far while that is shorter). */
static void lin_level(imuq_ahrs_f32_t *f, const float ai[3], const float z[3], uint32_t t)
{
    float d2 = 0.0f, dz = 0.0f, k = (float)t * f->k_l, kn;
    int i;
    UNROLL for (i = 0; i < 3; i++) {
        float d = clampf(ai[i] - f->lp_y[i], -0.5f, 0.5f);
        d2 += d * d;
        dz += d * z[i];
    }
    d2 = d2 - dz * dz > 0.0f ? d2 - dz * dz : 0.0f;
    kn = 1.0f / (float)imuq_ahrs_core_lin_n(&f->core);
    f->ms_l += (k > kn ? (k > 1.0f ? 1.0f : k) : kn) * (d2 - f->ms_l);
}

/* Inclination (per inclination block): y = low-pass of the block's mean R_gyr a; the correction turns q_acc's
 * "up" in the quasi-inertial frame, z_I, onto n = y / |y|: q_acc <- q_acc (x) (1, c), c = (d x z_I) / 2 with
 * d = n - (n.z_I) z_I, for a small turn (|d| < 2^-10: the shortest arc to O(turn^3)), the exact shortest arc
 * otherwise. 1/|y| is refreshed once per estimator block. The turns are summed for the estimator. */
/* z_I: q_acc's "up" in the quasi-inertial frame */
static void up_f32(imuq_quat_f32_t q, float z[3])
{
    z[0] = 2.0f * (q.x * q.z - q.w * q.y);
    z[1] = 2.0f * (q.y * q.z + q.w * q.x);
    z[2] = 1.0f - 2.0f * (q.x * q.x + q.y * q.y);
}

/* the inclination's first step: the linear-acceleration level and the low-pass of the block's mean */
PHASE void incl_lowpass(imuq_ahrs_f32_t *f, uint32_t fl)
{
    uint32_t t = f->core.pend_sub_time, na = f->core.pend_na, avg = imuq_ahrs_core_average(&f->core);
    float w = (fl & (IMUQ_AHRS_FLAG_AT_REST | IMUQ_AHRS_FLAG_RECOVERING)) ? f->w_rest : f->w_mot;
    float k = lp_k(w, t), inv = 1.0f / (float)na, z[3], ai[3];
    int i;
    f->core.incl_pend = 2;
    up_f32(f->acc, z);
    UNROLL for (i = 0; i < 3; i++) ai[i] = f->ai_p[i] * inv;
    lin_level(f, ai, z, t);
    UNROLL for (i = 0; i < 3; i++) {
        if (avg) { /* start-up: the running mean */
            f->lp_y[i] += (ai[i] - f->lp_y[i]) / (float)avg;
            f->lp_v[i] = f->lp_c[i] = 0.0f;
            continue;
        }
        f->lp_v[i] += k * (ai[i] - f->lp_y[i]) - SQRT2F * k * f->lp_v[i];
        f->lp_y[i] = imuq_kahan_f32(f->lp_y[i], k * f->lp_v[i], &f->lp_c[i]);
    }
}

/* a large turn: q_acc <- q_acc (x) the shortest arc (1 + n.z_I, n x z_I) normalised (c = n x z_I / 2 given) */
#if IMUQ_F32_SOFT
static void incl_arc(imuq_ahrs_f32_t *f, float dot, const float c[3])
{
    imuq_quat_f32_t s;
    float sn;
    s.w = 1.0f + dot; s.x = 2.0f * c[0]; s.y = 2.0f * c[1]; s.z = 2.0f * c[2];
    if (s.w <= 1e-6f && IMUQ_FABSF(s.x) + IMUQ_FABSF(s.y) + IMUQ_FABSF(s.z) <= 1e-6f) { s.w = 0.0f; s.x = 1.0f; } /* opposite */
    sn = 1.0f / IMUQ_SQRTF(s.w * s.w + s.x * s.x + s.y * s.y + s.z * s.z);
    s.w *= sn; s.x *= sn; s.y *= sn; s.z *= sn;
    f->acc = imuq_quat_normalize_f32(imuq_quat_mul_f32(f->acc, s));
}
#else
/* on an FPU out of line (rare), the product written out (imuq_quat_mul_f32's operations in its order: the same
 * result, without the call's frame below the turn's) */
PHASE void incl_arc(imuq_ahrs_f32_t *f, float dot, const float c[3])
{
    imuq_quat_f32_t s, a = f->acc, p;
    float sn;
    s.w = 1.0f + dot; s.x = 2.0f * c[0]; s.y = 2.0f * c[1]; s.z = 2.0f * c[2];
    if (s.w <= 1e-6f && IMUQ_FABSF(s.x) + IMUQ_FABSF(s.y) + IMUQ_FABSF(s.z) <= 1e-6f) { s.w = 0.0f; s.x = 1.0f; } /* opposite */
    sn = 1.0f / IMUQ_SQRTF(s.w * s.w + s.x * s.x + s.y * s.y + s.z * s.z);
    s.w *= sn; s.x *= sn; s.y *= sn; s.z *= sn;
    p.w = a.w * s.w - a.x * s.x - a.y * s.y - a.z * s.z;
    p.x = a.w * s.x + a.x * s.w + a.y * s.z - a.z * s.y;
    p.y = a.w * s.y - a.x * s.z + a.y * s.w + a.z * s.x;
    p.z = a.w * s.z + a.x * s.y - a.y * s.x + a.z * s.w;
    f->acc = imuq_quat_normalize_f32(p);
}
#endif

/* the inclination's second step: the correction from the low-pass's direction */
PHASE void incl_turn(imuq_ahrs_f32_t *f)
{
    float *phi = f->core.incl_last ? f->phi_p : f->phi;
    float r = f->rinv, n[3], z[3], d[3], c[3], dot;
    imuq_quat_f32_t q = f->acc;
    int i;
    f->core.incl_pend = 0;
    up_f32(q, z);
    if (r == 0.0f) { /* |y| < 1/2 g: exactly */
        float n2 = f->lp_y[0] * f->lp_y[0] + f->lp_y[1] * f->lp_y[1] + f->lp_y[2] * f->lp_y[2];
        if (!(n2 > 1.0f / 1024.0f)) return; /* |y| <= 1/32 g: no direction */
        r = 1.0f / IMUQ_SQRTF(n2);
    }
    UNROLL for (i = 0; i < 3; i++) n[i] = f->lp_y[i] * r;
    dot = n[0] * z[0] + n[1] * z[1] + n[2] * z[2];
    UNROLL for (i = 0; i < 3; i++) d[i] = n[i] - dot * z[i];
    c[0] = 0.5f * (d[1] * z[2] - d[2] * z[1]);
    c[1] = 0.5f * (d[2] * z[0] - d[0] * z[2]);
    c[2] = 0.5f * (d[0] * z[1] - d[1] * z[0]);
    if (IMUQ_FABSF(d[0]) < SMALL_TURN && IMUQ_FABSF(d[1]) < SMALL_TURN && IMUQ_FABSF(d[2]) < SMALL_TURN && dot > 0.0f) {
        f->acc.w = q.w - (q.x * c[0] + q.y * c[1] + q.z * c[2]);
        f->acc.x = q.x + (q.w * c[0] + q.y * c[2] - q.z * c[1]);
        f->acc.y = q.y + (q.w * c[1] - q.x * c[2] + q.z * c[0]);
        f->acc.z = q.z + (q.w * c[2] + q.x * c[1] - q.y * c[0]);
    } else {
        incl_arc(f, dot, c);
    }
    UNROLL for (i = 0; i < 3; i++) phi[i] += 2.0f * c[i];
}

/* the inclination's two steps (part 0: the low-pass, 1: the turn) */
static void phase_inclination(imuq_ahrs_f32_t *f, uint32_t fl, int part)
{
    if (part == 0) incl_lowpass(f, fl);
    else incl_turn(f);
}

/* One scalar Kalman measurement z - h.x = e with variance wv, in four steps as ahrs_q16.c: kalman_begin for the
 * bias block, then the scale block (their parts of P h and s = h P h + wv into the step's scratch), kalman_apply
 * for either block. */
#if IMUQ_F32_SOFT
PHASE void kalman_begin(imuq_ahrs_f32_t *f, const float h[6], float e, float wv, int blk)
{
    float s = blk ? f->sc_s : wv;
    int i, j, i0 = 3 * blk;
    for (i = i0; i < i0 + 3; i++) {
        f->sc[i] = 0.0f;
        for (j = i0; j < i0 + 3; j++) f->sc[i] += f->p[PIDX[i][j]] * h[j];
        s += h[i] * f->sc[i];
    }
    f->sc_e = e;
    f->sc_s = s;
}
PHASE void kalman_apply(imuq_ahrs_f32_t *f, int blk)
{
    const float *ph = f->sc;
    float k, s = f->sc_s;
    int i, j, i0 = 3 * blk;
    if (!(s > 0.0f)) return;
    for (i = i0; i < i0 + 3; i++) {
        k = ph[i] / s;
        f->x[i] += k * f->sc_e;
        for (j = i; j < i0 + 3; j++) f->p[PIDX[i][j]] -= k * ph[j];
    }
    for (i = i0; i < i0 + 3; i++) if (!(f->p[PIDX[i][i]] >= 0.0f)) f->p[PIDX[i][i]] = 0.0f;
}
#else
/* on an FPU written out (the block's packed entries: diagonal 0, 3, 5; off it 1, 2, 4), the same operations in the
 * same order */
PHASE void kalman_begin(imuq_ahrs_f32_t *f, const float h[6], float e, float wv, int blk)
{
    const float *p = &f->p[6 * blk], *hb = &h[3 * blk];
    float s = blk ? f->sc_s : wv, h0 = hb[0], h1 = hb[1], h2 = hb[2];
    float s0 = 0.0f + p[0] * h0 + p[1] * h1 + p[2] * h2;
    float s1 = 0.0f + p[1] * h0 + p[3] * h1 + p[4] * h2;
    float s2 = 0.0f + p[2] * h0 + p[4] * h1 + p[5] * h2;
    float *sc = &f->sc[3 * blk];
    s += h0 * s0;
    s += h1 * s1;
    s += h2 * s2;
    sc[0] = s0; sc[1] = s1; sc[2] = s2;
    f->sc_e = e;
    f->sc_s = s;
}
PHASE void kalman_apply(imuq_ahrs_f32_t *f, int blk)
{
    const float *ph = &f->sc[3 * blk];
    float *p = &f->p[6 * blk], *x = &f->x[3 * blk];
    float s = f->sc_s, e = f->sc_e, ph0 = ph[0], ph1 = ph[1], ph2 = ph[2], k;
    if (!(s > 0.0f)) return;
    k = ph0 / s; x[0] += k * e; p[0] -= k * ph0; p[1] -= k * ph1; p[2] -= k * ph2;
    k = ph1 / s; x[1] += k * e; p[3] -= k * ph1; p[4] -= k * ph2;
    k = ph2 / s; x[2] += k * e; p[5] -= k * ph2;
    if (!(p[0] >= 0.0f)) p[0] = 0.0f;
    if (!(p[3] >= 0.0f)) p[3] = 0.0f;
    if (!(p[5] >= 0.0f)) p[5] = 0.0f;
}
#endif

/* Estimator (per estimator block, in steps over the updates after it): regressor rows H = [R, -R diag(rate)]
 * (rows x, y of R = R_acc R_gyr, body -> earth) as R_acc times the latched block's sums (R_acc moves by the small
 * turns only), low-passed like the accelerometer; the measurement is the block's mean correction rate (rows x, y
 * of R_acc phi / T) in motion, the low-passed gyro at rest. The steps: est_regressor (one row each),
 * est_prepare, est_measure (one scalar measurement each), est_finish. */
static int est_slow(uint32_t fl) { return (fl & (IMUQ_AHRS_FLAG_AT_REST | IMUQ_AHRS_FLAG_RECOVERING)) != 0; }
static int est_learns(uint32_t fl) { return !(fl & (IMUQ_AHRS_FLAG_RECOVERING | IMUQ_AHRS_FLAG_GYRO_SATURATED)); }

/* regressor row i in two halves, as ahrs_q16.c: part 0 the bias entries (kept in the step's scratch), part 1 the
 * scale entries and the rest of the product with the estimate */
#if IMUQ_F32_SOFT
PHASE void est_regressor(imuq_ahrs_f32_t *f, int i, int part)
{
    float t = (float)f->core.pend_est_time * 1e-6f, hn = 1.0f / (float)f->core.pend_est_n;
    float w = est_slow(f->core.pend_est_fl) ? f->w_rest : f->w_mot;
    float k = w * t > K_MAX ? K_MAX : w * t, ra[9], acc = 0.0f;
    const float *sum = part ? f->usum_p : f->gsum_p;
    int j, m;
    rot_f32(f->acc, ra);
    for (j = 0; j < 3; j++) {
        float gb = 0.0f, hin;
        for (m = 0; m < 3; m++) gb += ra[3 * i + m] * sum[3 * m + j];
        if (part == 0) {
            hin = f->sc[j] = gb * hn;
            acc += hin * f->x[j];
        } else {
            hin = -gb * hn;
            acc += hin * f->x[3 + j];
        }
        svf(&f->h_v[6 * i + 3 * part + j], &f->h_y[6 * i + 3 * part + j], hin, k);
    }
    if (part == 0) f->sc_s = acc; /* the bias entries' share of the product */
    else svf(&f->h_v[12 + i], &f->h_y[12 + i], f->sc_s + acc, k);
}
#else
/* on an FPU: row i of R_acc alone, the sums by their indices (the same operations in the same order) */
PHASE void est_regressor(imuq_ahrs_f32_t *f, int i, int part)
{
    float t = (float)f->core.pend_est_time * 1e-6f, hn = 1.0f / (float)f->core.pend_est_n;
    float w = est_slow(f->core.pend_est_fl) ? f->w_rest : f->w_mot;
    float k = w * t > K_MAX ? K_MAX : w * t, r[3], acc = 0.0f;
    const float *sum = part ? f->usum_p : f->gsum_p, *xe = &f->x[3 * part];
    float *hv = &f->h_v[6 * i + 3 * part], *hy = &f->h_y[6 * i + 3 * part];
    int j;
    rot_row(f->acc, i, r);
    UNROLL for (j = 0; j < 3; j++) {
        float gb = 0.0f + r[0] * sum[j] + r[1] * sum[3 + j] + r[2] * sum[6 + j], hin;
        if (part == 0) hin = f->sc[j] = gb * hn;
        else hin = -gb * hn;
        acc += hin * xe[j];
        svf(&hv[j], &hy[j], hin, k);
    }
    if (part == 0) f->sc_s = acc; /* the bias entries' share of the product */
    else svf(&f->h_v[12 + i], &f->h_y[12 + i], f->sc_s + acc, k);
}
#endif

/* q_acc renormalised, 1/|y| refreshed, the process noise of the block's length added */
PHASE void est_prepare(imuq_ahrs_f32_t *f)
{
    float t = (float)f->core.pend_est_time * 1e-6f;
    int i;
    f->acc = imuq_quat_normalize_f32(f->acc);
    f->rinv = rinv_of(f->lp_y);
    UNROLL for (i = 0; i < 3; i++) {
        float *pb = &f->p[PIDX[i][i]], *ps = &f->p[PIDX[3 + i][3 + i]];
        if (*pb < f->pb0) *pb = *pb + f->vb * t > f->pb0 ? f->pb0 : *pb + f->vb * t;
        if (*ps < f->ps0) *ps = *ps + f->vs * t > f->ps0 ? f->ps0 : *ps + f->vs * t;
    }
}

/* measurement i's kalman_begin for block blk (the innovation computed again for either): at rest the low-passed gyro's axis i (i < 3), in motion row i */
PHASE void est_measure(imuq_ahrs_f32_t *f, int i, int blk)
{
    float inv = 1e6f / (float)f->core.pend_est_time, h[6], ra[9];
    int j;
    if (f->core.pend_est_fl & IMUQ_AHRS_FLAG_AT_REST) {
        UNROLL for (j = 0; j < 6; j++) h[j] = j == i ? 1.0f : 0.0f;
        kalman_begin(f, h, clampf(f->rg_y[i] - f->x[i], -1024.0f * f->sb0, 1024.0f * f->sb0),
                     f->wr * inv + f->sr2, blk);
    } else {
        float e, *r = &ra[3 * i];
#if IMUQ_F32_SOFT
        rot_f32(f->acc, ra);
#else
        rot_row(f->acc, i, r);
#endif
        e = -(r[0] * f->phi_p[0] + r[1] * f->phi_p[1] + r[2] * f->phi_p[2]) * inv + f->h_y[12 + i];
        UNROLL for (j = 0; j < 6; j++) e -= f->h_y[6 * i + j] * f->x[j];
        kalman_begin(f, &f->h_y[6 * i], clampf(e, -f->clip, f->clip), f->wm * inv + f->sm2, blk);
    }
}

/* the estimates clamped; returns 1 when a bias component is held at its limit (BIAS_LIMIT) */
PHASE int est_finish(imuq_ahrs_f32_t *f)
{
    int i;
    if (est_learns(f->core.pend_est_fl)) {
        UNROLL for (i = 0; i < 3; i++) {
            f->x[i] = clampf(f->x[i], -f->bmax, f->bmax);
            f->x[3 + i] = clampf(f->x[3 + i], -f->smax, f->smax);
        }
    }
    return IMUQ_FABSF(f->x[0]) >= f->bmax || IMUQ_FABSF(f->x[1]) >= f->bmax || IMUQ_FABSF(f->x[2]) >= f->bmax;
}

/* Time constant (per estimator block, after the estimator): in motion the inclination low-pass balances the
 * bias's drift over it, sigma_h tau, against the linear acceleration it lets through, sigma_L T_m / tau:
 * tau = sqrt(T_m sigma_L / sigma_h), i.e. w = sqrt2 / tau = w_l (x / sigma_b0^2)^(1/4) with x = sigma_h^2 / ms_l
 * (at most 2^32), between w_acc and w_rest (no level yet: w_rest); sigma_h^2 the mean variance of the bias's two
 * horizontal (earth) components (the vertical one does not tilt). */
PHASE void adapt_tilt(imuq_ahrs_f32_t *f)
{
    imuq_quat_f32_t q = imuq_quat_mul_f32(f->acc, f->gyr.q);
    float z[3], tr = 0.0f, zpz = 0.0f;
    int i, j;
    z[0] = 2.0f * (q.x * q.z - q.w * q.y);
    z[1] = 2.0f * (q.y * q.z + q.w * q.x);
    z[2] = 1.0f - 2.0f * (q.x * q.x + q.y * q.y);
    UNROLL for (i = 0; i < 3; i++) {
        tr += f->p[PIDX[i][i]];
        UNROLL for (j = 0; j < 3; j++) zpz += z[i] * f->p[PIDX[i][j]] * z[j];
    }
    f->sc_s = 0.5f * (tr - zpz);
}

/* ... and the time constant from it */
PHASE void adapt_rate(imuq_ahrs_f32_t *f)
{
    float sh2 = f->sc_s, w = f->w_rest;
    if (f->ms_l > 0.0f) {
        float x = sh2 > 0.0f ? sh2 / (f->pb0 * f->ms_l) : 0.0f; /* normalised, as ahrs_q16.c */
        w = f->w_l * IMUQ_SQRTF(IMUQ_SQRTF(x < 4294967296.0f ? x : 4294967296.0f));
    }
    if (w < f->w_acc) w = f->w_acc;
    f->w_mot = w < f->w_rest ? w : f->w_rest;
}

/* One deferred step of the latched blocks (at most one per update): the inclination step when due, else the
 * estimator's next step. Returns the flags (BIAS_LIMIT updated at the estimator's finish). */
PHASE uint32_t phase_step(imuq_ahrs_f32_t *f, uint32_t fl)
{
    int st, i;
    if (f->core.incl_pend) {
        phase_inclination(f, f->core.pend_fl, f->core.incl_pend - 1);
        return fl;
    }
    st = imuq_ahrs_core_est_step(&f->core, &i);
    switch (st) {
    case IMUQ_AHRS_STEP_ROW_BIAS: est_regressor(f, i, 0); break;
    case IMUQ_AHRS_STEP_ROW_SCALE: est_regressor(f, i, 1); break;
    case IMUQ_AHRS_STEP_PREPARE: est_prepare(f); break;
    case IMUQ_AHRS_STEP_PH_BIAS: est_measure(f, i, 0); break;
    case IMUQ_AHRS_STEP_PH_SCALE: est_measure(f, i, 1); break;
    case IMUQ_AHRS_STEP_KG_BIAS: kalman_apply(f, 0); break;
    case IMUQ_AHRS_STEP_KG_SCALE: kalman_apply(f, 1); break;
    case IMUQ_AHRS_STEP_FINISH: fl = IMUQ_AHRS_BIAS_LIMIT(fl, est_finish(f)); break;
    case IMUQ_AHRS_STEP_ADAPT_TILT: adapt_tilt(f); break;
    case IMUQ_AHRS_STEP_ADAPT_RATE: adapt_rate(f); break;
    default: break;
    }
    return fl;
}

/* A block's end: the rest step, then the block's sums latched for its deferred steps (bfl: the block's flags,
 * taken before what was still due of the latched blocks ran). */
PHASE uint32_t phase_block_end(imuq_ahrs_f32_t *f, uint32_t fl, int end, uint32_t bfl)
{
    int i;
    fl = phase_rest(f, fl);
    bfl = (bfl & ~IMUQ_AHRS_FLAG_AT_REST) | (fl & IMUQ_AHRS_FLAG_AT_REST);
    UNROLL for (i = 0; i < 3; i++) f->ai_p[i] = f->ai_sum[i];
    if (end & IMUQ_AHRS_END_EST) {
        UNROLL for (i = 0; i < 9; i++) { f->gsum_p[i] = f->gsum[i]; f->usum_p[i] = f->usum[i]; }
        UNROLL for (i = 0; i < 3; i++) f->phi_p[i] = f->phi[i];
        sums_reset_est(f);
    }
    imuq_ahrs_core_latch(&f->core, end, bfl);
    if (end & IMUQ_AHRS_END_EST) imuq_ahrs_core_est_done(&f->core);
    sums_reset_sub(f);
    imuq_ahrs_core_sub_done(&f->core);
    return fl;
}

/* One sample as the update takes it: g rad/s (finite, clipped), a in g (accel_ok: usable), sat: a gyro axis at its
 * full scale; end: the blocks that ended with it (imuq_ahrs_core_tick), or -1 when the update is complete. Passed
 * by address: one pointer instead of eight arguments. */
typedef struct {
    float g[3], a[3];
    int accel_ok, sat, end;
} sample_f32_t;

/* The per-sample part (its arrays in its own frame, off the deferred steps' stack), as ahrs_q16.c: returns the
 * flags and in s->end the blocks that ended, or -1 when the update is complete (initialisation, dt = 0). */
HOT_PHASE uint32_t phase_sample(imuq_ahrs_f32_t *f, sample_f32_t *s, uint32_t dt_us, uint32_t fl)
{
    const float *g = s->g, *a = s->a;
    float u[3], a2 = a[0] * a[0] + a[1] * a[1] + a[2] * a[2];
    int accel_ok = s->accel_ok;
#if IMUQ_F32_SOFT
    int i;
#else
    imuq_quat_f32_t q;
#endif
    s->end = -1;
    if (accel_ok && a2 < 1.0f / 256.0f) { accel_ok = 0; fl |= IMUQ_AHRS_FLAG_ACCEL_ZERO; } /* |a| < 1/16 g */
    if (s->sat) fl = imuq_ahrs_core_saturated(&f->core, fl);
    if (!accel_ok) fl |= IMUQ_AHRS_FLAG_ACCEL_REJECTED;
    else {
        if (a2 < 0.81f || a2 > 1.21f) fl |= IMUQ_AHRS_FLAG_ACCEL_MOVING;
#if IMUQ_F32_SOFT
        for (i = 0; i < 3; i++) f->accel_g[i] = a[i];
#else
        f->accel_g[0] = a[0]; f->accel_g[1] = a[1]; f->accel_g[2] = a[2];
#endif
    }
    if (imuq_ahrs_core_cal_take(&f->core, fl)) {
        if (f->core.cal_n == 1) { f->cal_sum[0] = f->cal_sum[1] = f->cal_sum[2] = 0.0f; f->cal_moved = 0; }
#if IMUQ_F32_SOFT
        for (i = 0; i < 3; i++) f->cal_sum[i] += g[i];
#else
        f->cal_sum[0] += g[0]; f->cal_sum[1] += g[1]; f->cal_sum[2] += g[2];
#endif
    }
    if (!(fl & IMUQ_AHRS_FLAG_INITIALISED)) {
        if (accel_ok) {
#if IMUQ_F32_SOFT
            phase_initialise(f, g, a);
#else
            const float gi[3] = {g[0], g[1], g[2]}, ai[3] = {a[0], a[1], a[2]}; /* copies: s stays in registers */
            phase_initialise(f, gi, ai);
#endif
            fl = imuq_ahrs_core_initialised(&f->core, fl);
            return imuq_ahrs_core_end(&f->core, fl, 0, s->sat);
        }
#if IMUQ_F32_SOFT
        phase_strapdown(f, g, dt_us, u); /* before the first usable accelerometer sample: the gyro alone */
        return imuq_ahrs_core_end(&f->core, fl, dt_us, s->sat);
    }
    if (dt_us == 0) return imuq_ahrs_core_end(&f->core, fl, 0, s->sat);
    phase_strapdown(f, g, dt_us, u);
    phase_accumulate(f, g, a, accel_ok, u);
#else /* (one strapdown in line; q_gyr from it to the sums in registers) */
    }
    /* dt = 0 (before the first usable accelerometer sample too: the strapdown would not integrate) */
    if (dt_us == 0) return imuq_ahrs_core_end(&f->core, fl, 0, s->sat);
    phase_strapdown(f, g, dt_us, u, &q);
    /* before the first usable accelerometer sample: the gyro alone */
    if (!(fl & IMUQ_AHRS_FLAG_INITIALISED)) return imuq_ahrs_core_end(&f->core, fl, dt_us, s->sat);
    phase_accumulate(f, g, a, accel_ok, u, q);
#endif
    s->end = imuq_ahrs_core_tick(&f->core, fl, dt_us, accel_ok);
    return fl;
}

/* The update, as ahrs_q16.c: the per-sample phases, then at a block's end what is still due of the latched
 * blocks (low sample rates only), the rest step and the latch, else one deferred step. */
HOT uint32_t update(imuq_ahrs_f32_t *f, sample_f32_t *s, uint32_t dt_us, uint32_t fl)
{
    fl = phase_sample(f, s, dt_us, fl);
    if (s->end < 0) return fl;
    if (s->end & IMUQ_AHRS_END_SUB) {
        uint32_t bfl = fl | f->core.sub_flags;
        while (f->core.incl_pend || ((s->end & IMUQ_AHRS_END_EST) && f->core.est_stage)) fl = phase_step(f, fl);
        fl = phase_block_end(f, fl, s->end, bfl);
    } else if (IMUQ_F32_SOFT || f->core.incl_pend || f->core.est_stage) { /* a step is due (most updates: none) */
        fl = phase_step(f, fl);
    }
#if IMUQ_F32_SOFT
    return imuq_ahrs_core_end(&f->core, fl, dt_us, s->sat);
#else
    return imuq_ahrs_core_end_inline(&f->core, fl, dt_us, s->sat); /* the sample's end, in line on an FPU */
#endif
}

/* SI input (in its own frame): g clipped to the range's full scale, a finite and below 1e6 g (a NaN or an
 * infinity fails the comparison; as ahrs_q16.c, clamped to +-16 g); returns 0 when the gyro is not finite (the
 * sample is ignored), else 1 */
#define CLIP_G(i) do { if (g[i] >= fs) { g[i] = fs; sat = 1; } if (g[i] <= -fs) { g[i] = -fs; sat = 1; } } while (0)
#if IMUQ_F32_SOFT
#define CLIP_G3() do { for (i = 0; i < 3; i++) CLIP_G(i); } while (0)
#define SI_PHASE PHASE
#else /* on an FPU in line and written out: the sample in registers */
#define CLIP_G3() do { CLIP_G(0); CLIP_G(1); CLIP_G(2); } while (0)
#define SI_PHASE HOT
#endif
SI_PHASE int si_input(const imuq_ahrs_f32_t *f, imuq_vec3_f32_t gyro, imuq_vec3_f32_t accel, sample_f32_t *s)
{
    float fs = f->gyro_fs, *g = s->g;
    int sat = 0, accel_ok;
#if IMUQ_F32_SOFT
    int i;
#else
    s->sat = s->accel_ok = 0; s->a[0] = s->a[1] = s->a[2] = 0.0f; /* (in line: defined on every path for the compiler) */
#endif
    if (!isfinite(gyro.x) || !isfinite(gyro.y) || !isfinite(gyro.z)) return 0;
    g[0] = gyro.x; g[1] = gyro.y; g[2] = gyro.z;
    CLIP_G3();
    accel_ok = IMUQ_FABSF(accel.x) < 1e6f && IMUQ_FABSF(accel.y) < 1e6f && IMUQ_FABSF(accel.z) < 1e6f;
    s->a[0] = accel_ok ? clampf(accel.x, -16.0f, 16.0f) : 0.0f;
    s->a[1] = accel_ok ? clampf(accel.y, -16.0f, 16.0f) : 0.0f;
    s->a[2] = accel_ok ? clampf(accel.z, -16.0f, 16.0f) : 0.0f;
    s->sat = sat;
    s->accel_ok = accel_ok;
    return 1;
}
#undef CLIP_G
#undef CLIP_G3

ENTRY uint32_t imuq_ahrs_update_f32(imuq_ahrs_f32_t *f, imuq_vec3_f32_t gyro, imuq_vec3_f32_t accel, uint32_t dt_us)
{
    sample_f32_t s;
    int ok = si_input(f, gyro, accel, &s);
    uint32_t fl = imuq_ahrs_core_begin(&f->core, &dt_us);
    if ((fl & IMUQ_AHRS_FLAG_DT_ZERO) && (fl & IMUQ_AHRS_FLAG_INITIALISED)) return f->core.flags = fl;
    if (!ok) return f->core.flags = fl | IMUQ_AHRS_FLAG_BAD_INPUT;
    if (!s.accel_ok) fl |= IMUQ_AHRS_FLAG_BAD_INPUT;
    return update(f, &s, dt_us, fl);
}

/* counts -> rad/s and g; an axis is at full scale when count + 32766 (as uint16) is above 65532 (+-32767 and
 * -32768) */
#if IMUQ_F32_SOFT
static void raw_input(const imuq_ahrs_f32_t *f, const imuq_raw_t *raw, sample_f32_t *s)
{
    float gk = f->gyro_k, lsb = f->accel_k; /* as imuq_gyro_to_rads_f32; 1 / LSB per g */
    s->sat = raw->gx >= 32767 || raw->gx <= -32767 || raw->gy >= 32767 || raw->gy <= -32767 || raw->gz >= 32767 ||
             raw->gz <= -32767;
    s->accel_ok = raw->ax < 32767 && raw->ax > -32767 && raw->ay < 32767 && raw->ay > -32767 &&
                  raw->az < 32767 && raw->az > -32767;
    s->g[0] = (float)raw->gx * gk; s->g[1] = (float)raw->gy * gk; s->g[2] = (float)raw->gz * gk;
    s->a[0] = (float)raw->ax * lsb; s->a[1] = (float)raw->ay * lsb; s->a[2] = (float)raw->az * lsb;
}
#else
/* on an FPU: the tests without branches, and none when the sums of the squared counts are below 32767^2 (no
 * count at full scale: the usual case; one test for the two, their bitwise or being at least either) */
#define FULL(v) ((uint16_t)((v) + 32766) > 65532u)
#define SQ(v) ((uint32_t)((int32_t)(v) * (int32_t)(v)))
HOT void raw_input(const imuq_ahrs_f32_t *f, const imuq_raw_t raw, sample_f32_t *s)
{
    float gk = f->gyro_k, lsb = f->accel_k; /* as imuq_gyro_to_rads_f32; 1 / LSB per g */
    uint32_t sg = SQ(raw.gx) + SQ(raw.gy) + SQ(raw.gz), sa = SQ(raw.ax) + SQ(raw.ay) + SQ(raw.az);
    if ((sg | sa) < 32767u * 32767u) {
        s->sat = 0;
        s->accel_ok = 1;
    } else {
        s->sat = sg < 32767u * 32767u ? 0 : FULL(raw.gx) | FULL(raw.gy) | FULL(raw.gz);
        s->accel_ok = sa < 32767u * 32767u ? 1 : !(FULL(raw.ax) | FULL(raw.ay) | FULL(raw.az));
    }
    s->g[0] = (float)raw.gx * gk; s->g[1] = (float)raw.gy * gk; s->g[2] = (float)raw.gz * gk;
    s->a[0] = (float)raw.ax * lsb; s->a[1] = (float)raw.ay * lsb; s->a[2] = (float)raw.az * lsb;
}
#undef FULL
#undef SQ
#endif

ENTRY uint32_t imuq_ahrs_update_raw_f32(imuq_ahrs_f32_t *f, imuq_raw_t raw, uint32_t dt_us)
{
    uint32_t fl = imuq_ahrs_core_begin(&f->core, &dt_us);
    sample_f32_t s;
    if ((fl & IMUQ_AHRS_FLAG_DT_ZERO) && (fl & IMUQ_AHRS_FLAG_INITIALISED)) return f->core.flags = fl;
#if IMUQ_F32_SOFT
    raw_input(f, &raw, &s);
#else
    raw_input(f, raw, &s);
#endif
    return update(f, &s, dt_us, fl);
}

imuq_quat_f32_t imuq_ahrs_get_quat_f32(const imuq_ahrs_f32_t *f)
{
    return imuq_quat_normalize_f32(imuq_quat_mul_f32(f->acc, f->gyr.q));
}

imuq_vec3_f32_t imuq_ahrs_get_euler_f32(const imuq_ahrs_f32_t *f) { return imuq_quat_to_euler_f32(imuq_ahrs_get_quat_f32(f)); }

imuq_vec3_f32_t imuq_ahrs_get_gravity_f32(const imuq_ahrs_f32_t *f)
{
    imuq_quat_f32_t q = imuq_ahrs_get_quat_f32(f);
    imuq_vec3_f32_t v;
    v.x = 2.0f * (q.x * q.z - q.w * q.y);
    v.y = 2.0f * (q.y * q.z + q.w * q.x);
    v.z = q.w * q.w - q.x * q.x - q.y * q.y + q.z * q.z;
    return v;
}

imuq_vec3_f32_t imuq_ahrs_get_linear_accel_f32(const imuq_ahrs_f32_t *f)
{
    imuq_vec3_f32_t g = imuq_ahrs_get_gravity_f32(f), l;
    l.x = f->accel_g[0] - g.x;
    l.y = f->accel_g[1] - g.y;
    l.z = f->accel_g[2] - g.z;
    return l;
}

imuq_vec3_f32_t imuq_ahrs_get_bias_f32(const imuq_ahrs_f32_t *f)
{
    imuq_vec3_f32_t b;
    b.x = f->x[0]; b.y = f->x[1]; b.z = f->x[2];
    return b;
}

imuq_vec3_f32_t imuq_ahrs_get_scale_f32(const imuq_ahrs_f32_t *f)
{
    imuq_vec3_f32_t s;
    s.x = f->x[3]; s.y = f->x[4]; s.z = f->x[5];
    return s;
}

uint32_t imuq_ahrs_get_flags_f32(const imuq_ahrs_f32_t *f) { return f->core.flags; }

void imuq_ahrs_set_bias_f32(imuq_ahrs_f32_t *f, imuq_vec3_f32_t bias)
{
    if (isfinite(bias.x) && isfinite(bias.y) && isfinite(bias.z)) {
        f->x[0] = clampf(bias.x, -f->bmax, f->bmax);
        f->x[1] = clampf(bias.y, -f->bmax, f->bmax);
        f->x[2] = clampf(bias.z, -f->bmax, f->bmax);
    }
}

void imuq_ahrs_calibrate_start_f32(imuq_ahrs_f32_t *f) { imuq_ahrs_core_cal_start(&f->core); }

int32_t imuq_ahrs_calibrate_finish_f32(imuq_ahrs_f32_t *f)
{
    int32_t n = imuq_ahrs_core_cal_finish(&f->core);
    int i, j;
    if (n < 0) return n;
    if (f->cal_moved) return IMUQ_AHRS_CAL_MOVED;
    for (i = 0; i < 3; i++) {
        f->x[i] = clampf(f->cal_sum[i] / (float)n, -f->bmax, f->bmax);
        for (j = 0; j < 3; j++) if (j != i) f->p[PIDX[i][j]] = 0.0f;
        f->p[PIDX[i][i]] = f->sr2;
    }
    return n;
}

size_t imuq_ahrs_state_size_f32(void) { return sizeof(imuq_ahrs_f32_t); }

static void put_quat(const imuq_ahrs_f32_t *f, float *out)
{
    imuq_quat_f32_t q = imuq_ahrs_get_quat_f32(f);
    out[0] = q.w; out[1] = q.x; out[2] = q.y; out[3] = q.z;
}

size_t imuq_ahrs_run_f32(imuq_ahrs_f32_t *f, const float *si, const uint32_t *dt_us, size_t n, float *out,
                         uint32_t *out_flags)
{
    size_t i;
    for (i = 0; i < n; i++) {
        imuq_vec3_f32_t g, a;
        uint32_t fl;
        g.x = si[6 * i]; g.y = si[6 * i + 1]; g.z = si[6 * i + 2];
        a.x = si[6 * i + 3]; a.y = si[6 * i + 4]; a.z = si[6 * i + 5];
        fl = imuq_ahrs_update_f32(f, g, a, dt_us[i]);
        if (out != NULL) put_quat(f, &out[4 * i]);
        if (out_flags != NULL) out_flags[i] = fl;
    }
    return n;
}

size_t imuq_ahrs_run_raw_f32(imuq_ahrs_f32_t *f, const int16_t *raw, const uint32_t *dt_us, size_t n, float *out,
                             uint32_t *out_flags)
{
    size_t i;
    for (i = 0; i < n; i++) {
        uint32_t fl = imuq_ahrs_update_raw_f32(f, imuq_raw_from_counts(&raw[6 * i]), dt_us[i]);
        if (out != NULL) put_quat(f, &out[4 * i]);
        if (out_flags != NULL) out_flags[i] = fl;
    }
    return n;
}

/* ---- the wire outputs (Q16, as a device sends them): imuq_f32_to_q16 per component ---- */
#include "imuq/quat_q16.h"

void imuq_ahrs_get_output_f32(const imuq_ahrs_f32_t *f, imuq_ahrs_output_t *out)
{
    out->q = imuq_quat_f32_to_q16(imuq_ahrs_get_quat_f32(f));
    out->bias = imuq_vec3_f32_to_q16(imuq_ahrs_get_bias_f32(f));
    out->flags = f->core.flags;
}
