/* Heading from a magnetometer, float twin (imuq/heading.h): the same phases as heading_q16.c, single precision. */
#include "imuq/heading_f32.h"
#include <math.h>
#include <string.h>
#include "imuq/quat_f32.h"
#include "ahrs_core.h"
#include "heading_core.h"

#define DEG_MILLI_TO_RAD 1.74532925e-5f /* pi / 180 / 1000 */

static float inv_tau(uint32_t tau_us) { return tau_us ? 1.0f / (float)tau_us : 0.0f; }

void imuq_heading_init_f32(imuq_heading_f32_t *h, const imuq_heading_settings_t *settings)
{
    imuq_heading_settings_t s = settings ? *settings : imuq_heading_settings_default_value;
    imuq_heading_settings_clamp(&s);
    imuq_heading_core_init(&h->core, &s);
    h->r_mag = inv_tau(s.tau_mag_us);
    h->r_cur = inv_tau(s.current_tau_us);
    h->r_ref = inv_tau(s.ref_tau_us);
    h->delta = 0.0f;
    h->bv[0] = h->bv[1] = h->bv[2] = 0.0f;
    h->turn = (float)s.new_field_rate_mdps * DEG_MILLI_TO_RAD;
    h->cs[0] = 1.0f;
    h->cs[1] = 0.0f;
    h->nd[0] = h->nd[1] = h->ref[0] = h->ref[1] = h->cand[0] = h->cand[1] = 0.0f;
}

/* gain dt / tau, at most 1 (r = 1 / tau; 0: no low-pass, gain 1) */
static float gain(float r, uint32_t dt) { float k = r * (float)dt; return (r == 0.0f || k > 1.0f) ? 1.0f : k; }

/* a hash of the sample's bits (a stuck sensor repeats them exactly) */
static uint16_t bits_hash(imuq_vec3_f32_t m)
{
    uint32_t u[3];
    memcpy(u, &m.x, 4); memcpy(&u[1], &m.y, 4); memcpy(&u[2], &m.z, 4);
    return (uint16_t)((u[0] * 40503u) ^ (u[1] * 2654435761u) ^ (u[2] * 97u) ^ (u[2] >> 16));
}

/* phase_input: a usable sample (finite, below IMUQ_HEADING_MAG_MAX_UT, not all zero) */
static int phase_input(imuq_vec3_f32_t m)
{
    const float lim = (float)IMUQ_HEADING_MAG_MAX_UT;
    if (!(fabsf(m.x) < lim && fabsf(m.y) < lim && fabsf(m.z) < lim)) return 0; /* NaN fails too */
    return m.x != 0.0f || m.y != 0.0f || m.z != 0.0f;
}

/* phase_field: the field in the 6-axis earth frame, its norm and dip low-passed; returns the earth-frame field */
static imuq_vec3_f32_t phase_field(imuq_heading_f32_t *h, const imuq_ahrs_f32_t *f, imuq_vec3_f32_t m, uint32_t dt)
{
    const imuq_vec3_f32_t e = imuq_quat_rotate_f32(imuq_ahrs_get_quat_f32(f), m);
    const float hor = sqrtf(e.x * e.x + e.y * e.y);
    const float norm = sqrtf(hor * hor + e.z * e.z);
    const float dip = atan2f(-e.z, hor);
    if (h->nd[0] == 0.0f) {
        h->nd[0] = norm;
        h->nd[1] = dip;
    } else {
        const float k = gain(h->r_cur, dt);
        h->nd[0] += k * (norm - h->nd[0]);
        h->nd[1] += k * (dip - h->nd[1]);
    }
    return e;
}

/* the heading disagreement: the field's horizontal direction turned by delta, against north (rad, (-pi, pi]) */
static float disagreement(const imuq_heading_f32_t *h, imuq_vec3_f32_t e)
{
    const float c = h->cs[0], s = h->cs[1];
    const float cd = c * c - s * s, sd = 2.0f * c * s; /* cos, sin delta */
    return atan2f(cd * e.x - sd * e.y, sd * e.x + cd * e.y);
}

static int within(const float nd[2], const float r[2], float tol, float dip_tol)
{
    return fabsf(nd[0] - r[0]) < tol * r[0] && fabsf(nd[1] - r[1]) < dip_tol;
}

#define PI_F 3.14159265f

/* an angle (rad, |a| < 3 pi) wrapped to (-pi, pi] */
static float wrap(float a) { return a > PI_F ? a - 2.0f * PI_F : (a <= -PI_F ? a + 2.0f * PI_F : a); }

/* phase_test: the state machine's inputs, then its step (psi: the field's heading in the 6-axis frame) */
static unsigned phase_test(imuq_heading_f32_t *h, const imuq_ahrs_f32_t *f, float dis, float psi, uint32_t dt,
                           uint32_t *fl)
{
    const float tol = (float)h->core.norm_tol_pct * 0.01f;
    const float dip_tol = (float)h->core.dip_tol13 * (1.0f / 8192.0f), hd_tol = (float)h->core.hd_tol13 * (1.0f / 8192.0f);
    const int in_ref = within(h->nd, h->ref, tol, dip_tol) &&
                       (!imuq_heading_core_heading_test(&h->core, *fl) || fabsf(dis) < hd_tol);
    const int in_cand = within(h->nd, h->cand, tol, dip_tol) &&
                        fabsf(wrap(psi - (float)h->core.cand_hd13 * (1.0f / 8192.0f))) < 2.0f * hd_tol &&
                        h->nd[0] >= (float)IMUQ_HEADING_FIELD_MIN_UT && h->nd[0] <= (float)IMUQ_HEADING_FIELD_MAX_UT;
    const float g2 = f->rg_y[0] * f->rg_y[0] + f->rg_y[1] * f->rg_y[1] + f->rg_y[2] * f->rg_y[2];
    return imuq_heading_core_step(&h->core, in_ref, in_cand, g2 >= h->turn * h->turn, fabsf(dis) >= 0.5f * hd_tol, dt,
                                  fl);
}

/* an angle (rad, |a| <= pi) in rad x 2^13, rounded to nearest */
static int16_t q13(float a)
{
    const float x = a * 8192.0f;
    return (int16_t)(x >= 0.0f ? x + 0.5f : x - 0.5f);
}

/* phase_learn: the reference and the candidate follow the low-passed norm and dip */
static void phase_learn(imuq_heading_f32_t *h, unsigned act, float psi, uint32_t dt)
{
    const float k = gain(h->r_ref, dt);
    if (act & IMUQ_HEADING_DO_REF) {
        h->ref[0] += k * (h->nd[0] - h->ref[0]);
        h->ref[1] += k * (h->nd[1] - h->ref[1]);
    }
    if (act & IMUQ_HEADING_DO_CAND) {
        h->cand[0] += k * (h->nd[0] - h->cand[0]);
        h->cand[1] += k * (h->nd[1] - h->cand[1]);
    }
    if (act & IMUQ_HEADING_DO_RESTART) {
        h->cand[0] = h->nd[0];
        h->cand[1] = h->nd[1];
        h->core.cand_hd13 = q13(psi);
    }
    if (act & IMUQ_HEADING_DO_TAKE) {
        h->ref[0] = h->cand[0];
        h->ref[1] = h->cand[1];
    }
}

/* cos and sin of a half step |a| <= pi / 2 (k <= 1, |dis| <= pi) by their Taylor series in nested form, to the
 * terms a^12 / a^11 (the first omitted term < 6e-9 at pi / 2, below float's rounding): no libm call (newlib's
 * cosf/sinf cost ~100 instructions each and use double instructions on a double-precision FPU) */
static float cos_half(float a2)
{
    const float c5 = 1.0f - a2 * (1.0f / 132.0f);
    const float c4 = 1.0f - a2 * (1.0f / 90.0f) * c5;
    const float c3 = 1.0f - a2 * (1.0f / 56.0f) * c4;
    const float c2 = 1.0f - a2 * (1.0f / 30.0f) * c3;
    const float c1 = 1.0f - a2 * (1.0f / 12.0f) * c2;
    return 1.0f - a2 * 0.5f * c1;
}

/* sin(a) / a for |a| <= pi / 2, as cos_half */
static float sin_half_over(float a2)
{
    const float s4 = 1.0f - a2 * (1.0f / 110.0f);
    const float s3 = 1.0f - a2 * (1.0f / 72.0f) * s4;
    const float s2 = 1.0f - a2 * (1.0f / 42.0f) * s3;
    const float s1 = 1.0f - a2 * (1.0f / 20.0f) * s2;
    return 1.0f - a2 * (1.0f / 6.0f) * s1;
}

/* the drift of the 6-axis heading over dt (rad): the bias vector learnt from kdis (k dis) along the body's "up",
 * then (up . bv) dt */
static float drift(imuq_heading_f32_t *h, const imuq_ahrs_f32_t *f, float kdis, uint32_t dt, int learn)
{
    const imuq_vec3_f32_t g = imuq_ahrs_get_gravity_f32(f);
    const float up[3] = {g.x, g.y, g.z};
    const float lim = (float)IMUQ_HEADING_BIAS_MAX_MRADPS * 1e-3f;
    float rate = 0.0f;
    int i;
    for (i = 0; i < 3; i++) {
        if (learn) {
            float b = h->bv[i] + kdis * up[i] * (h->r_mag * (1e6f / 16.0f)); /* kdis up / (16 tau_mag) */
            if (b > lim) b = lim;
            if (b < -lim) b = -lim;
            h->bv[i] = b;
        }
        rate += h->bv[i] * up[i];
    }
    return rate * ((float)dt * 1e-6f);
}

/* phase_correct: delta follows the disagreement and the learnt drift (held while disturbed; at least 1 / n in the
 * fast start) */
static void phase_correct(imuq_heading_f32_t *h, const imuq_ahrs_f32_t *f, float dis, uint32_t dt, uint32_t *fl)
{
    const float km = gain(h->r_mag, dt);
    float k = !(*fl & IMUQ_HEADING_FLAG_DISTURBED) ? km : ((*fl & IMUQ_HEADING_FLAG_VALID) ? 0.0f : 0.5f * km);
    if (h->core.start_n) {
        const float ki = 1.0f / (float)h->core.start_n;
        if (k < ki) k = ki;
        h->core.start_n = (ki <= km || h->core.start_n == UINT16_MAX) ? 0u : (uint16_t)(h->core.start_n + 1u);
    }
    {
        float step = k * dis;
        if ((*fl & IMUQ_HEADING_FLAG_VALID) && !(*fl & IMUQ_HEADING_FLAG_DISTURBED)) {
            step += drift(h, f, step, dt, h->core.start_n == 0u);
        }
        if (step != 0.0f) {
            const float a = 0.5f * step, a2 = a * a;
            const float ca = cos_half(a2), sa = a * sin_half_over(a2);
            float c = h->cs[0] * ca - h->cs[1] * sa, s = h->cs[1] * ca + h->cs[0] * sa;
            const float n = 1.5f - 0.5f * (c * c + s * s); /* one Newton step to |cs| = 1 */
            h->cs[0] = c * n;
            h->cs[1] = s * n;
            h->delta = wrap(h->delta + step);
        }
    }
    if (fabsf(dis) * 16384.0f < (float)h->core.hd_tol13) *fl &= ~(uint32_t)IMUQ_HEADING_REACQUIRE;
}

uint32_t imuq_heading_update_f32(imuq_heading_f32_t *h, const imuq_ahrs_f32_t *f, imuq_vec3_f32_t mag_ut,
                                 uint32_t dt_us)
{
    uint32_t fl = h->core.flags & (IMUQ_HEADING_FLAG_VALID | IMUQ_HEADING_FLAG_DISTURBED | IMUQ_HEADING_REACQUIRE);
    if (!phase_input(mag_ut) || !(f->core.flags & IMUQ_AHRS_FLAG_INITIALISED) || imuq_heading_core_stuck(&h->core, bits_hash(mag_ut))) {
        return imuq_heading_core_skip(&h->core, dt_us);
    }
    {
        const uint32_t dt = imuq_heading_core_dt(&h->core, dt_us, &fl);
        const imuq_vec3_f32_t e = phase_field(h, f, mag_ut, dt);
        const float dis = disagreement(h, e);
        const float psi = wrap(dis + h->delta);
        const unsigned act = phase_test(h, f, dis, psi, dt, &fl);
        phase_learn(h, act, psi, dt);
        phase_correct(h, f, dis, dt, &fl);
    }
    h->core.flags = (uint16_t)fl;
    return fl & IMUQ_HEADING_PUBLIC;
}

imuq_quat_f32_t imuq_heading_get_quat_f32(const imuq_heading_f32_t *h, const imuq_ahrs_f32_t *f)
{
    const imuq_quat_f32_t q = imuq_ahrs_get_quat_f32(f);
    const float c = h->cs[0], s = h->cs[1];
    imuq_quat_f32_t r;
    r.w = c * q.w - s * q.z;
    r.x = c * q.x - s * q.y;
    r.y = c * q.y + s * q.x;
    r.z = c * q.z + s * q.w;
    return r;
}

float imuq_heading_get_offset_f32(const imuq_heading_f32_t *h) { return h->delta; }

imuq_vec3_f32_t imuq_heading_get_field_f32(const imuq_heading_f32_t *h)
{
    imuq_vec3_f32_t v;
    v.x = h->ref[0];
    v.y = h->ref[1];
    v.z = 0.0f;
    return v;
}

uint32_t imuq_heading_get_flags_f32(const imuq_heading_f32_t *h) { return h->core.flags & IMUQ_HEADING_PUBLIC; }

size_t imuq_heading_state_size_f32(void) { return sizeof(imuq_heading_f32_t); }

static void run_out(imuq_heading_f32_t *h, const imuq_ahrs_f32_t *f, size_t i, uint32_t fl, float *out_q,
                    uint32_t *out_flags, uint32_t *out_hflags)
{
    if (out_q) {
        const imuq_quat_f32_t q = imuq_heading_get_quat_f32(h, f);
        out_q[4 * i] = q.w; out_q[4 * i + 1] = q.x; out_q[4 * i + 2] = q.y; out_q[4 * i + 3] = q.z;
    }
    if (out_flags) out_flags[i] = fl;
    if (out_hflags) out_hflags[i] = h->core.flags & IMUQ_HEADING_PUBLIC;
}

static uint32_t run_mag(imuq_heading_f32_t *h, const imuq_ahrs_f32_t *f, const float *mag, const uint8_t *mag_ok,
                        size_t i, uint32_t mdt)
{
    if (!mag_ok || mag_ok[i]) {
        imuq_vec3_f32_t m;
        m.x = mag[3 * i]; m.y = mag[3 * i + 1]; m.z = mag[3 * i + 2];
        (void)imuq_heading_update_f32(h, f, m, mdt);
        return 0u;
    }
    return mdt;
}

static uint32_t add_upto(uint32_t a, uint32_t b) { return a > UINT32_MAX - b ? UINT32_MAX : a + b; }

size_t imuq_heading_run_f32(imuq_ahrs_f32_t *f, imuq_heading_f32_t *h, const float *in, const uint32_t *dt_us,
                            const float *mag, const uint8_t *mag_ok, size_t n, float *out_q, uint32_t *out_flags,
                            uint32_t *out_hflags)
{
    uint32_t mdt = 0u;
    for (size_t i = 0; i < n; i++) {
        imuq_vec3_f32_t g, a;
        uint32_t fl;
        g.x = in[6 * i]; g.y = in[6 * i + 1]; g.z = in[6 * i + 2];
        a.x = in[6 * i + 3]; a.y = in[6 * i + 4]; a.z = in[6 * i + 5];
        fl = imuq_ahrs_update_f32(f, g, a, dt_us[i]);
        mdt = run_mag(h, f, mag, mag_ok, i, add_upto(mdt, dt_us[i]));
        run_out(h, f, i, fl, out_q, out_flags, out_hflags);
    }
    return n;
}

size_t imuq_heading_run_raw_f32(imuq_ahrs_f32_t *f, imuq_heading_f32_t *h, const int16_t *raw,
                                const uint32_t *dt_us, const float *mag, const uint8_t *mag_ok, size_t n, float *out_q,
                                uint32_t *out_flags, uint32_t *out_hflags)
{
    uint32_t mdt = 0u;
    for (size_t i = 0; i < n; i++) {
        const uint32_t fl = imuq_ahrs_update_raw_f32(f, imuq_raw_from_counts(&raw[6 * i]), dt_us[i]);
        mdt = run_mag(h, f, mag, mag_ok, i, add_upto(mdt, dt_us[i]));
        run_out(h, f, i, fl, out_q, out_flags, out_hflags);
    }
    return n;
}
