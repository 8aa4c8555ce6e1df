/* Tests of the heading module twins (imuq_heading_*_q16 / _f32) on a simulated turning body in a known field:
 * convergence to magnetic north, the 6-axis attitude kept bit for bit without a magnetometer, every documented
 * bad input (zero, saturated, NaN/Inf, stuck, 10x the field, a magnet stuck to the board for minutes): rejected and
 * flagged, the heading held by the gyro, never NaN, re-acquired within 10 s of the field's return; every accepted
 * setting at its extremes with extreme input (under ASan/UBSan by make test-c-san); the calibration's contract. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <math.h>
#include <float.h>

#include <cmocka.h>

#include "imuq/imuq.h"

#define PI 3.14159265358979323846
#define D2R (PI / 180.0)
#define RATE_HZ 200
#define DT_US (1000000u / RATE_HZ)

typedef struct { double w, x, y, z; } qd_t;

static qd_t qd_mul(qd_t a, qd_t b)
{
    qd_t r;
    r.w = a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z;
    r.x = a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y;
    r.y = a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x;
    r.z = a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w;
    return r;
}
static qd_t qd_conj(qd_t q) { qd_t r = {q.w, -q.x, -q.y, -q.z}; return r; }
/* v in body axes of a body -> earth q: R(q)^T v */
static void qd_to_body(qd_t q, const double v[3], double out[3])
{
    qd_t p = {0, v[0], v[1], v[2]};
    qd_t r = qd_mul(qd_mul(qd_conj(q), p), q);
    out[0] = r.x; out[1] = r.y; out[2] = r.z;
}

/* the motion: turning about "up" at 30 deg/s from a heading of 70 deg, rolling +-20 deg at 0.08 Hz */
static qd_t truth(double t)
{
    const double yaw = (70.0 + 30.0 * t) * D2R, roll = 20.0 * D2R * sin(2 * PI * 0.08 * t);
    qd_t z = {cos(yaw / 2), 0, 0, sin(yaw / 2)}, x = {cos(roll / 2), sin(roll / 2), 0, 0};
    return qd_mul(z, x);
}

/* the earth field: 48 uT, dip 65 deg, north = +y (ENU) */
static void earth_field(double m[3])
{
    m[0] = 0.0;
    m[1] = 48.0 * cos(65.0 * D2R);
    m[2] = -48.0 * sin(65.0 * D2R);
}

/* sample k (k >= 1): body rate over [t_{k-1}, t_k] (rad/s), accelerometer (g), field in body axes (uT) */
static void sample(int k, double gyro[3], double acc[3], double mag[3])
{
    const double dt = 1.0 / RATE_HZ;
    qd_t a = truth((k - 1) * dt), b = truth(k * dt), d = qd_mul(qd_conj(a), b);
    double s = sqrt(d.x * d.x + d.y * d.y + d.z * d.z), ang = 2 * atan2(s, d.w), up[3] = {0, 0, 1}, me[3];
    if (d.w < 0) { d.w = -d.w; d.x = -d.x; d.y = -d.y; d.z = -d.z; ang = 2 * atan2(s, d.w); }
    gyro[0] = s > 0 ? d.x / s * ang / dt : 0;
    gyro[1] = s > 0 ? d.y / s * ang / dt : 0;
    gyro[2] = s > 0 ? d.z / s * ang / dt : 0;
    qd_to_body(b, up, acc);
    earth_field(me);
    qd_to_body(b, me, mag);
}

/* heading error of an estimate (deg): the rotation about "up" of q_est (x) q_true^-1 */
static double heading_err_deg(double w, double x, double y, double z, qd_t t)
{
    qd_t e = qd_mul((qd_t){w, x, y, z}, qd_conj(t));
    double h = 2 * atan2(e.z, e.w) / D2R;
    while (h > 180) h -= 360;
    while (h < -180) h += 360;
    return h;
}

/* A disturbance applied to the body-axis field between two times (s). */
typedef enum { DIST_NONE, DIST_ZERO, DIST_SATURATED, DIST_NAN, DIST_STUCK, DIST_TENFOLD, DIST_MAGNET } dist_t;

typedef struct {
    imuq_ahrs_q16_t fq;
    imuq_heading_q16_t hq;
    imuq_ahrs_f32_t ff;
    imuq_heading_f32_t hf;
} pair_t;

typedef struct {
    double err_q, err_f;       /* last heading errors, deg */
    double max_during;         /* largest |error| while disturbed (either twin), deg */
    double flagged_frac;       /* share of disturbed magnetometer samples flagged (DISTURBED or REJECTED) */
    double back_after_s;       /* seconds after the end until DISTURBED cleared in both twins (-1: never) */
    int nan_seen;
} run_t;

static run_t run(dist_t kind, double t_on, double t_off, double t_end, const imuq_heading_settings_t *hs)
{
    pair_t *p = calloc(1, sizeof *p);
    run_t r = {0, 0, 0, 0, -1, 0};
    long flagged = 0, dist_n = 0;
    double stuck[3] = {0, 0, 0};
    const int n = (int)(t_end * RATE_HZ);
    assert_non_null(p);
    imuq_ahrs_init_q16(&p->fq, NULL);
    imuq_ahrs_init_f32(&p->ff, NULL);
    imuq_heading_init_q16(&p->hq, hs);
    imuq_heading_init_f32(&p->hf, hs);
    for (int k = 1; k <= n; k++) {
        const double t = k / (double)RATE_HZ;
        double g[3], a[3], m[3];
        sample(k, g, a, m);
        {
            imuq_rate25_t gq = {(int32_t)lround(g[0] * 33554432.0), (int32_t)lround(g[1] * 33554432.0),
                                (int32_t)lround(g[2] * 33554432.0)};
            imuq_vec3_q16_t aq = {(int32_t)lround(a[0] * 65536), (int32_t)lround(a[1] * 65536),
                                  (int32_t)lround(a[2] * 65536)};
            imuq_vec3_f32_t gf = {(float)g[0], (float)g[1], (float)g[2]}, af = {(float)a[0], (float)a[1], (float)a[2]};
            imuq_ahrs_update_q16(&p->fq, gq, aq, k == 1 ? 0u : DT_US);
            imuq_ahrs_update_f32(&p->ff, gf, af, k == 1 ? 0u : DT_US);
        }
        if (k % 2 == 0) { /* the magnetometer at 100 Hz */
            const int on = kind != DIST_NONE && t >= t_on && t < t_off;
            uint32_t fq, ff;
            float mf[3];
            if (on) {
                switch (kind) {
                case DIST_ZERO: m[0] = m[1] = m[2] = 0; break;
                case DIST_SATURATED: m[0] = 5000; break;
                case DIST_NAN: m[1] = (k / 2) % 2 ? NAN : INFINITY; break;
                case DIST_STUCK:
                    if (stuck[0] == 0 && stuck[1] == 0 && stuck[2] == 0) memcpy(stuck, m, sizeof stuck);
                    memcpy(m, stuck, sizeof stuck);
                    break;
                case DIST_TENFOLD: m[0] *= 10; m[1] *= 10; m[2] *= 10; break;
                case DIST_MAGNET: m[0] += 40; m[1] -= 25; m[2] += 30; break; /* fixed on the board */
                default: break;
                }
            }
            for (int i = 0; i < 3; i++) mf[i] = (float)m[i];
            {
                imuq_vec3_q16_t mq = {isfinite(m[0]) ? (int32_t)lround(m[0] * 65536) : INT32_MAX,
                                      isfinite(m[1]) ? (int32_t)lround(m[1] * 65536) : INT32_MAX,
                                      isfinite(m[2]) ? (int32_t)lround(m[2] * 65536) : INT32_MAX};
                imuq_vec3_f32_t mv = {mf[0], mf[1], mf[2]};
                fq = imuq_heading_update_q16(&p->hq, &p->fq, mq, 2 * DT_US);
                ff = imuq_heading_update_f32(&p->hf, &p->ff, mv, 2 * DT_US);
            }
            if (on && t >= t_on + 1.0) {
                const uint32_t bad = IMUQ_HEADING_FLAG_DISTURBED | IMUQ_HEADING_FLAG_REJECTED;
                dist_n++;
                flagged += (fq & bad) && (ff & bad);
            }
            if (kind != DIST_NONE && t >= t_off && r.back_after_s < 0 &&
                !(fq & IMUQ_HEADING_FLAG_DISTURBED) && !(ff & IMUQ_HEADING_FLAG_DISTURBED) &&
                !(fq & IMUQ_HEADING_FLAG_REJECTED) && !(ff & IMUQ_HEADING_FLAG_REJECTED))
                r.back_after_s = t - t_off;
        }
        {
            const imuq_quat_q16_t q = imuq_heading_get_quat_q16(&p->hq, &p->fq);
            const imuq_quat_f32_t qf = imuq_heading_get_quat_f32(&p->hf, &p->ff);
            const qd_t tr = truth(t);
            r.nan_seen |= !(isfinite(qf.w) && isfinite(qf.x) && isfinite(qf.y) && isfinite(qf.z));
            r.err_q = heading_err_deg(q.w / 65536.0, q.x / 65536.0, q.y / 65536.0, q.z / 65536.0, tr);
            r.err_f = heading_err_deg(qf.w, qf.x, qf.y, qf.z, tr);
            if (kind != DIST_NONE && t >= t_on && t < t_off) {
                if (fabs(r.err_q) > r.max_during) r.max_during = fabs(r.err_q);
                if (fabs(r.err_f) > r.max_during) r.max_during = fabs(r.err_f);
            }
        }
    }
    r.flagged_frac = dist_n ? (double)flagged / (double)dist_n : 1.0;
    free(p);
    return r;
}

static void test_converges_to_magnetic_north(void **state)
{
    (void)state;
    /* the 6-axis filter starts at heading 0, the body at 70 deg: the magnetometer turns it to north */
    run_t r = run(DIST_NONE, 0, 0, 40.0, NULL);
    assert_true(fabs(r.err_q) < 0.5);
    assert_true(fabs(r.err_f) < 0.5);
    assert_false(r.nan_seen);
}

static void check_disturbance(dist_t kind, double minutes)
{
    const double on = 40.0, off = on + 60.0 * minutes;
    run_t r = run(kind, on, off, off + 40.0, NULL);
    print_message("disturbance %d: flagged %.3f, max error during %.3f deg, back after %.2f s, end %.3f / %.3f\n",
                  (int)kind, r.flagged_frac, r.max_during, r.back_after_s, r.err_q, r.err_f);
    assert_false(r.nan_seen);
    assert_true(r.flagged_frac > 0.95);          /* rejected and flagged */
    assert_true(r.max_during < 1.0);             /* the heading held by the gyro */
    assert_true(r.back_after_s >= 0 && r.back_after_s < 10.0); /* re-acquired within 10 s */
    assert_true(fabs(r.err_q) < 0.5 && fabs(r.err_f) < 0.5);
}

static void test_zero_field(void **state) { (void)state; check_disturbance(DIST_ZERO, 1.0); }
static void test_saturated_field(void **state) { (void)state; check_disturbance(DIST_SATURATED, 1.0); }
static void test_nonfinite_field(void **state) { (void)state; check_disturbance(DIST_NAN, 1.0); }
static void test_stuck_field(void **state) { (void)state; check_disturbance(DIST_STUCK, 1.0); }
static void test_tenfold_field(void **state) { (void)state; check_disturbance(DIST_TENFOLD, 1.0); }
static void test_magnet_on_the_board_for_minutes(void **state) { (void)state; check_disturbance(DIST_MAGNET, 3.0); }

static void test_without_magnetometer_the_6axis_attitude(void **state)
{
    imuq_ahrs_q16_t fq;
    imuq_ahrs_f32_t ff;
    imuq_heading_q16_t hq;
    imuq_heading_f32_t hf;
    (void)state;
    imuq_ahrs_init_q16(&fq, NULL);
    imuq_ahrs_init_f32(&ff, NULL);
    imuq_heading_init_q16(&hq, NULL);
    imuq_heading_init_f32(&hf, NULL);
    for (int k = 1; k <= 2000; k++) {
        double g[3], a[3], m[3];
        sample(k, g, a, m);
        imuq_rate25_t gq = {(int32_t)lround(g[0] * 33554432.0), (int32_t)lround(g[1] * 33554432.0),
                            (int32_t)lround(g[2] * 33554432.0)};
        imuq_vec3_q16_t aq = {(int32_t)lround(a[0] * 65536), (int32_t)lround(a[1] * 65536), (int32_t)lround(a[2] * 65536)};
        imuq_vec3_f32_t gf = {(float)g[0], (float)g[1], (float)g[2]}, af = {(float)a[0], (float)a[1], (float)a[2]};
        imuq_ahrs_update_q16(&fq, gq, aq, DT_US);
        imuq_ahrs_update_f32(&ff, gf, af, DT_US);
        {
            imuq_quat_q16_t a6 = imuq_ahrs_get_quat_q16(&fq), a9 = imuq_heading_get_quat_q16(&hq, &fq);
            imuq_quat_f32_t b6 = imuq_ahrs_get_quat_f32(&ff), b9 = imuq_heading_get_quat_f32(&hf, &ff);
            assert_memory_equal(&a6, &a9, sizeof a6);
            assert_memory_equal(&b6, &b9, sizeof b6);
        }
    }
    assert_int_equal(imuq_heading_get_flags_q16(&hq), 0);
    assert_int_equal(imuq_heading_get_offset_q16(&hq), 0);
}

static void test_before_the_6axis_filter_is_initialised(void **state)
{
    imuq_ahrs_q16_t fq;
    imuq_heading_q16_t hq;
    imuq_vec3_q16_t m = {0, 20 * 65536, -40 * 65536};
    (void)state;
    imuq_ahrs_init_q16(&fq, NULL);
    imuq_heading_init_q16(&hq, NULL);
    assert_int_equal(imuq_heading_update_q16(&hq, &fq, m, 10000u), IMUQ_HEADING_FLAG_REJECTED);
}

static uint32_t lcg(uint32_t *s) { *s = *s * 1664525u + 1013904223u; return *s; }

static void test_settings_extremes_with_extreme_input(void **state)
{
    (void)state;
    for (int variant = 0; variant < 3; variant++) {
        imuq_heading_settings_t s;
        uint32_t *v = (uint32_t *)(void *)&s;
        const size_t nf = sizeof s / sizeof(uint32_t);
        uint32_t seed = 12345u + (uint32_t)variant;
        for (size_t i = 0; i < nf; i++) v[i] = variant == 0 ? 0u : (variant == 1 ? UINT32_MAX : lcg(&seed));
        {
            imuq_ahrs_q16_t fq;
            imuq_ahrs_f32_t ff;
            imuq_heading_q16_t hq;
            imuq_heading_f32_t hf;
            imuq_ahrs_init_q16(&fq, NULL);
            imuq_ahrs_init_f32(&ff, NULL);
            imuq_heading_init_q16(&hq, &s);
            imuq_heading_init_f32(&hf, &s);
            for (int k = 1; k <= 6000; k++) {
                double g[3], a[3], m[3];
                const uint32_t r = lcg(&seed);
                const uint32_t dt = (r & 7u) == 0 ? UINT32_MAX : ((r & 7u) == 1 ? 0u : (r >> 12));
                sample(k, g, a, m);
                {
                    imuq_rate25_t gq = {(int32_t)lround(g[0] * 33554432.0), (int32_t)lround(g[1] * 33554432.0),
                                        (int32_t)lround(g[2] * 33554432.0)};
                    imuq_vec3_q16_t aq = {(int32_t)lround(a[0] * 65536), (int32_t)lround(a[1] * 65536),
                                          (int32_t)lround(a[2] * 65536)};
                    imuq_vec3_f32_t gf = {(float)g[0], (float)g[1], (float)g[2]};
                    imuq_vec3_f32_t af = {(float)a[0], (float)a[1], (float)a[2]};
                    imuq_vec3_q16_t mq = {(int32_t)lcg(&seed), (int32_t)lcg(&seed), (int32_t)lcg(&seed)};
                    imuq_vec3_f32_t mf;
                    imuq_ahrs_update_q16(&fq, gq, aq, DT_US);
                    imuq_ahrs_update_f32(&ff, gf, af, DT_US);
                    if (r & 0x100u) { /* a plausible field, else any int32 / any float bits */
                        mq.x = (int32_t)lround(m[0] * 65536 * (1 + (r >> 28)));
                        mq.y = (int32_t)lround(m[1] * 65536);
                        mq.z = (int32_t)lround(m[2] * 65536);
                    }
                    mf.x = (r & 0x200u) ? (float)m[0] : (float)mq.x * 1e-3f;
                    mf.y = (r & 0x400u) ? (float)m[1] : ((r & 0x800u) ? -INFINITY : FLT_MAX);
                    mf.z = (float)m[2];
                    imuq_heading_update_q16(&hq, &fq, mq, dt);
                    imuq_heading_update_f32(&hf, &ff, mf, dt);
                }
                {
                    const imuq_quat_q16_t q = imuq_heading_get_quat_q16(&hq, &fq);
                    const imuq_quat_f32_t qf = imuq_heading_get_quat_f32(&hf, &ff);
                    const double nq = sqrt((double)q.w * q.w + (double)q.x * q.x + (double)q.y * q.y +
                                           (double)q.z * q.z) / 65536.0;
                    const double nf2 = sqrt((double)qf.w * qf.w + (double)qf.x * qf.x + (double)qf.y * qf.y +
                                            (double)qf.z * qf.z);
                    assert_true(fabs(nq - 1.0) < 1e-3);
                    assert_true(fabs(nf2 - 1.0) < 1e-3);
                }
            }
        }
    }
}

static void test_magcal(void **state)
{
    imuq_magcal_q16_t c;
    imuq_magcal_f32_t cf;
    const int16_t counts[3] = {-32768, 32767, 120};
    imuq_vec3_q16_t m = {123456, -654321, INT32_MAX}, r;
    imuq_vec3_f32_t rf;
    (void)state;
    imuq_magcal_identity_q16(&c);
    r = imuq_magcal_apply_q16(&c, m);
    assert_memory_equal(&r, &m, sizeof r);
    c.offset[2] = -65536; /* INT32_MAX + 1 uT saturates */
    r = imuq_magcal_apply_q16(&c, m);
    assert_int_equal(r.z, INT32_MAX);
    /* QMC5883L at 2 G: 120 counts = 1 uT exactly */
    r = imuq_mag_counts_to_ut_q16(counts, 1u, 120u);
    assert_int_equal(r.z, 65536);
    assert_int_equal(r.x, -(int32_t)((32768 * 65536LL + 60) / 120));
    r = imuq_mag_counts_to_ut_q16(counts, 1u, 0u);
    assert_int_equal(r.x, 0);
    imuq_magcal_identity_f32(&cf);
    cf.offset[0] = 1.0f;
    cf.matrix[4] = 2.0f;
    rf = imuq_magcal_apply_f32(&cf, imuq_mag_counts_to_ut_f32(counts, 3u, 20u));
    assert_true(fabsf(rf.x - (-32768 * 0.15f - 1.0f)) < 1e-3f);
    assert_true(fabsf(rf.y - 2.0f * 32767 * 0.15f) < 1e-3f);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_converges_to_magnetic_north),
        cmocka_unit_test(test_zero_field),
        cmocka_unit_test(test_saturated_field),
        cmocka_unit_test(test_nonfinite_field),
        cmocka_unit_test(test_stuck_field),
        cmocka_unit_test(test_tenfold_field),
        cmocka_unit_test(test_magnet_on_the_board_for_minutes),
        cmocka_unit_test(test_without_magnetometer_the_6axis_attitude),
        cmocka_unit_test(test_before_the_6axis_filter_is_initialised),
        cmocka_unit_test(test_settings_extremes_with_extreme_input),
        cmocka_unit_test(test_magcal),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
