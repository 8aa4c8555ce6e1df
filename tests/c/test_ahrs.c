/* Tests of the 6-axis filter twins (imuq_ahrs_*_q16 / _f32): initial attitude, documented outcomes of bad input
 * (zero and saturated accelerometer, dt = 0 and huge dt, saturated gyro, NaN/Inf), rest and bias learning,
 * recovery from any attitude error (the hostile cases of issue 10), explicit calibration, the twins' agreement,
 * and every accepted setting at its extremes with extreme input (run under ASan/UBSan by make test-c-san). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <math.h>

#include <cmocka.h>

#include "imuq/imuq.h"

#define PI 3.14159265358979323846
#define D2R (PI / 180.0)

/* ---- a tiny double-precision motion model: body -> earth quaternion, the sensor readings it implies ---- */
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
static qd_t qd_axis(double ax, double ay, double az, double ang)
{
    double n = sqrt(ax * ax + ay * ay + az * az), s = sin(ang / 2) / n;
    qd_t r = {cos(ang / 2), ax * s, ay * s, az * s};
    return r;
}
/* gravity ("up", g) in body axes: R(q)^T e_z */
static void qd_up(qd_t q, double up[3])
{
    up[0] = 2 * (q.x * q.z - q.w * q.y);
    up[1] = 2 * (q.y * q.z + q.w * q.x);
    up[2] = q.w * q.w - q.x * q.x - q.y * q.y + q.z * q.z;
}
/* inclination error (deg) between the true attitude and an estimate */
static double incl_deg(qd_t t, double ew, double ex, double ey, double ez)
{
    double n = sqrt(ew * ew + ex * ex + ey * ey + ez * ez), a[3], b[3], c;
    qd_t e = {ew / n, ex / n, ey / n, ez / n};
    qd_up(t, a);
    qd_up(e, b);
    c = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    return acos(c > 1 ? 1 : (c < -1 ? -1 : c)) / D2R;
}

/* ---- one filter of either arithmetic behind one interface (SI input: rad/s and g) ---- */
typedef struct {
    int q16;
    imuq_ahrs_q16_t fq;
    imuq_ahrs_f32_t ff;
} twin_t;

static void twin_init(twin_t *t, int q16, const imuq_ahrs_settings_t *s)
{
    t->q16 = q16;
    if (q16) imuq_ahrs_init_q16(&t->fq, s); else imuq_ahrs_init_f32(&t->ff, s);
}
static uint32_t twin_update(twin_t *t, const double g[3], const double a[3], uint32_t dt)
{
    if (t->q16) {
        imuq_rate25_t r;
        imuq_vec3_q16_t v;
        r.x = (int32_t)lrint(g[0] * IMUQ_RATE25_ONE); r.y = (int32_t)lrint(g[1] * IMUQ_RATE25_ONE);
        r.z = (int32_t)lrint(g[2] * IMUQ_RATE25_ONE);
        v.x = (int32_t)lrint(a[0] * 65536.0); v.y = (int32_t)lrint(a[1] * 65536.0); v.z = (int32_t)lrint(a[2] * 65536.0);
        return imuq_ahrs_update_q16(&t->fq, r, v, dt);
    } else {
        imuq_vec3_f32_t r = {(float)g[0], (float)g[1], (float)g[2]}, v = {(float)a[0], (float)a[1], (float)a[2]};
        return imuq_ahrs_update_f32(&t->ff, r, v, dt);
    }
}
static void twin_quat(const twin_t *t, double q[4])
{
    if (t->q16) {
        imuq_quat_q16_t v = imuq_ahrs_get_quat_q16(&t->fq);
        q[0] = v.w / 65536.0; q[1] = v.x / 65536.0; q[2] = v.y / 65536.0; q[3] = v.z / 65536.0;
    } else {
        imuq_quat_f32_t v = imuq_ahrs_get_quat_f32(&t->ff);
        q[0] = v.w; q[1] = v.x; q[2] = v.y; q[3] = v.z;
    }
}
static void twin_bias(const twin_t *t, double b[3])
{
    if (t->q16) {
        imuq_vec3_q16_t v = imuq_ahrs_get_bias_q16(&t->fq);
        b[0] = v.x / 65536.0; b[1] = v.y / 65536.0; b[2] = v.z / 65536.0;
    } else {
        imuq_vec3_f32_t v = imuq_ahrs_get_bias_f32(&t->ff);
        b[0] = v.x; b[1] = v.y; b[2] = v.z;
    }
}
static double twin_incl(const twin_t *t, qd_t truth)
{
    double q[4];
    twin_quat(t, q);
    return incl_deg(truth, q[0], q[1], q[2], q[3]);
}
static void twin_cal_start(twin_t *t)
{
    if (t->q16) imuq_ahrs_calibrate_start_q16(&t->fq); else imuq_ahrs_calibrate_start_f32(&t->ff);
}
static int32_t twin_cal_finish(twin_t *t)
{
    return t->q16 ? imuq_ahrs_calibrate_finish_q16(&t->fq) : imuq_ahrs_calibrate_finish_f32(&t->ff);
}

/* still at attitude q for n samples of dt us, with gyro bias b (rad/s) and specific force scale s (1 = at rest) */
static uint32_t hold(twin_t *t, qd_t q, const double b[3], double s, int n, uint32_t dt)
{
    double up[3], a[3];
    uint32_t fl = 0;
    int i;
    qd_up(q, up);
    for (i = 0; i < 3; i++) a[i] = up[i] * s;
    for (i = 0; i < n; i++) fl = twin_update(t, b, a, dt);
    return fl;
}

static const double NO_BIAS[3] = {0, 0, 0};

static void test_initial_attitude_from_gravity(void **st)
{
    int k;
    (void)st;
    for (k = 0; k < 2; k++) {
        twin_t t;
        qd_t roll30 = qd_axis(1, 0, 0, 30 * D2R), flip = qd_axis(1, 0, 0, PI);
        uint32_t fl;
        twin_init(&t, k, NULL);
        fl = hold(&t, roll30, NO_BIAS, 1.0, 1, 0);
        assert_true(fl & IMUQ_AHRS_FLAG_INITIALISED);
        assert_true(fl & IMUQ_AHRS_FLAG_STARTUP);
        assert_true(twin_incl(&t, roll30) < 0.01);
        twin_init(&t, k, NULL);
        hold(&t, flip, NO_BIAS, 1.0, 1, 0); /* exactly upside down: a 180 deg roll, not garbage */
        assert_true(twin_incl(&t, flip) < 0.01);
    }
}

static void test_bad_input_outcomes(void **st)
{
    imuq_ahrs_q16_t f;
    imuq_ahrs_f32_t g;
    imuq_raw_t z = {0, 0, 0, 0, 0, 0}, level = {0, 0, 2048, 0, 0, 0}, sat = {0, 0, 2048, 32767, 0, 0};
    imuq_raw_t asat = {32767, 0, 2048, 0, 0, 0};
    imuq_quat_q16_t q0, q1;
    uint32_t fl;
    int i;
    (void)st;
    imuq_ahrs_init_q16(&f, NULL);
    /* a zero vector before initialisation: not used, not initialised */
    fl = imuq_ahrs_update_raw_q16(&f, z, 1000);
    assert_true((fl & IMUQ_AHRS_FLAG_ACCEL_ZERO) && (fl & IMUQ_AHRS_FLAG_ACCEL_REJECTED));
    assert_false(fl & IMUQ_AHRS_FLAG_INITIALISED);
    fl = imuq_ahrs_update_raw_q16(&f, level, 0);
    assert_true(fl & IMUQ_AHRS_FLAG_INITIALISED);
    for (i = 0; i < 100; i++) imuq_ahrs_update_raw_q16(&f, level, 1000);
    /* dt = 0 once initialised: ignored, nothing changes */
    q0 = imuq_ahrs_get_quat_q16(&f);
    fl = imuq_ahrs_update_raw_q16(&f, sat, 0);
    assert_true(fl & IMUQ_AHRS_FLAG_DT_ZERO);
    assert_false(fl & IMUQ_AHRS_FLAG_GYRO_SATURATED);
    q1 = imuq_ahrs_get_quat_q16(&f);
    assert_memory_equal(&q0, &q1, sizeof q0);
    /* dt beyond dt_max_us: clamped */
    fl = imuq_ahrs_update_raw_q16(&f, level, 5000000u);
    assert_true(fl & IMUQ_AHRS_FLAG_DT_CLAMPED);
    /* a saturated gyro axis: flagged, recovery period (1 s) that then ends */
    fl = imuq_ahrs_update_raw_q16(&f, sat, 1000);
    assert_true((fl & IMUQ_AHRS_FLAG_GYRO_SATURATED) && (fl & IMUQ_AHRS_FLAG_RECOVERING));
    for (i = 0; i < 500; i++) fl = imuq_ahrs_update_raw_q16(&f, level, 1000);
    assert_true(fl & IMUQ_AHRS_FLAG_RECOVERING);
    for (i = 0; i < 600; i++) fl = imuq_ahrs_update_raw_q16(&f, level, 1000);
    assert_false(fl & IMUQ_AHRS_FLAG_RECOVERING);
    /* a saturated accelerometer axis: the sample's accelerometer is not used */
    fl = imuq_ahrs_update_raw_q16(&f, asat, 1000);
    assert_true(fl & IMUQ_AHRS_FLAG_ACCEL_REJECTED);
    /* the same in float, and NaN / Inf / huge values never poison it */
    imuq_ahrs_init_f32(&g, NULL);
    imuq_ahrs_update_raw_f32(&g, level, 0);
    {
        imuq_vec3_f32_t ok = {0.01f, 0.0f, 0.0f}, up = {0.0f, 0.0f, 1.0f}, nan3 = {NAN, 0.0f, 0.0f};
        imuq_vec3_f32_t inf3 = {0.0f, INFINITY, 0.0f}, huge = {1e30f, -1e30f, 1e30f};
        imuq_quat_f32_t a, b;
        a = imuq_ahrs_get_quat_f32(&g);
        fl = imuq_ahrs_update_f32(&g, nan3, up, 1000);
        assert_true(fl & IMUQ_AHRS_FLAG_BAD_INPUT);
        b = imuq_ahrs_get_quat_f32(&g);
        assert_memory_equal(&a, &b, sizeof a); /* a non-finite gyro: the sample is ignored */
        fl = imuq_ahrs_update_f32(&g, ok, nan3, 1000);
        assert_true((fl & IMUQ_AHRS_FLAG_BAD_INPUT) && (fl & IMUQ_AHRS_FLAG_ACCEL_REJECTED));
        fl = imuq_ahrs_update_f32(&g, ok, inf3, 1000);
        assert_true(fl & IMUQ_AHRS_FLAG_ACCEL_REJECTED);
        fl = imuq_ahrs_update_f32(&g, huge, huge, 1000);
        assert_true(fl & IMUQ_AHRS_FLAG_GYRO_SATURATED);
        for (i = 0; i < 2000; i++) imuq_ahrs_update_f32(&g, (i & 1) ? huge : ok, (i % 3) ? up : huge, 1000);
        b = imuq_ahrs_get_quat_f32(&g);
        assert_true(isfinite(b.w) && isfinite(b.x) && isfinite(b.y) && isfinite(b.z));
        assert_true(fabsf(b.w * b.w + b.x * b.x + b.y * b.y + b.z * b.z - 1.0f) < 1e-4f);
    }
}

/* an uncalibrated gyro (6, -3, 2 deg/s) on a still, tilted sensor: rest is found (bias-independent), the bias
 * is learned and the attitude is right within 10 s */
static void test_rest_learns_an_uncalibrated_bias(void **st)
{
    int k;
    (void)st;
    for (k = 0; k < 2; k++) {
        twin_t t;
        qd_t q = qd_mul(qd_axis(0, 0, 1, 0.7), qd_axis(1, 1, 0, 20 * D2R));
        double b[3] = {6 * D2R, -3 * D2R, 2 * D2R}, e[3];
        uint32_t fl;
        int i;
        twin_init(&t, k, NULL);
        hold(&t, q, b, 1.0, 1, 0);
        fl = hold(&t, q, b, 1.0, 10000, 1000); /* 10 s at 1 kHz */
        assert_true(fl & IMUQ_AHRS_FLAG_AT_REST);
        twin_bias(&t, e);
        for (i = 0; i < 3; i++) assert_true(fabs(e[i] - b[i]) < 0.05 * D2R);
        assert_true(twin_incl(&t, q) < 0.1);
    }
}

/* issue 23, row 15: a gyro bias beyond bias_max (40 deg/s against the default 30) cannot be corrected; the
 * estimate is held at the limit and BIAS_LIMIT says so (it failed before: AT_REST alone, all seemingly well);
 * 20 deg/s, within the limit, is learnt and not flagged; the flag clears once the bias is back within it */
static void test_bias_beyond_the_limit_is_flagged(void **st)
{
    int k;
    (void)st;
    for (k = 0; k < 2; k++) {
        twin_t t;
        qd_t q = qd_axis(1, 0, 0, 10 * D2R);
        double big[3] = {40 * D2R, 0, 0}, ok[3] = {20 * D2R, -5 * D2R, 0}, e[3];
        uint32_t fl;
        twin_init(&t, k, NULL);
        hold(&t, q, big, 1.0, 1, 0);
        fl = hold(&t, q, big, 1.0, 20000, 1000); /* 20 s still at 1 kHz */
        assert_true(fl & IMUQ_AHRS_FLAG_BIAS_LIMIT);
        twin_bias(&t, e);
        assert_true(fabs(e[0] - 30 * D2R) < 1e-3);
        twin_init(&t, k, NULL);
        hold(&t, q, ok, 1.0, 1, 0);
        fl = hold(&t, q, ok, 1.0, 20000, 1000);
        assert_false(fl & IMUQ_AHRS_FLAG_BIAS_LIMIT);
        assert_true(fl & IMUQ_AHRS_FLAG_AT_REST);
        twin_init(&t, k, NULL);
        hold(&t, q, big, 1.0, 1, 0);
        hold(&t, q, big, 1.0, 20000, 1000);
        fl = hold(&t, q, ok, 1.0, 20000, 1000); /* the sensor's bias back within the limit */
        assert_false(fl & IMUQ_AHRS_FLAG_BIAS_LIMIT);
    }
}

/* issue 10, hostile case 1: the sensor is tipped by 30 deg during a 1 s gap in the samples (the gap's dt is
 * clamped to 100 ms: the turn is never seen by the gyro), then lies still at exactly 1 g for 300 s: within 10 s
 * the attitude is right to 1 deg, and stays so; at rest, nothing rejected */
static void test_recovers_from_a_turn_in_a_sample_gap(void **st)
{
    int k;
    (void)st;
    for (k = 0; k < 2; k++) {
        twin_t t;
        qd_t q0 = qd_axis(0, 1, 0, 5 * D2R), q1 = qd_mul(qd_axis(1, 0, 0, 30 * D2R), q0);
        double worst = 0;
        uint32_t fl;
        int s;
        twin_init(&t, k, NULL);
        hold(&t, q0, NO_BIAS, 1.0, 1, 0);
        hold(&t, q0, NO_BIAS, 1.0, 5000, 1000);
        fl = hold(&t, q1, NO_BIAS, 1.0, 1, 1000000u);
        assert_true(fl & IMUQ_AHRS_FLAG_DT_CLAMPED);
        assert_true(twin_incl(&t, q1) > 25.0); /* the turn is unseen at first */
        hold(&t, q1, NO_BIAS, 1.0, 10000, 1000);
        assert_true(twin_incl(&t, q1) < 1.0);
        for (s = 0; s < 290; s++) {
            fl = hold(&t, q1, NO_BIAS, 1.0, 1000, 1000);
            if (twin_incl(&t, q1) > worst) worst = twin_incl(&t, q1);
        }
        assert_true(worst < 1.0);
        assert_true(fl & IMUQ_AHRS_FLAG_AT_REST);
        assert_false(fl & IMUQ_AHRS_FLAG_ACCEL_REJECTED);
    }
}

/* issue 10, hostile case 2: an uncalibrated 6 deg/s bias and 4 s of a sustained 1.3 g (specific force 30 %
 * beyond gravity, tilted by a horizontal acceleration), then still: right to 1 deg within 10 s of rest */
static void test_recovers_from_bias_and_sustained_acceleration(void **st)
{
    int k;
    (void)st;
    for (k = 0; k < 2; k++) {
        twin_t t;
        qd_t q = qd_axis(1, 0, 0, 10 * D2R);
        double b[3] = {6 * D2R, 0, -2 * D2R}, up[3], lin[3], a[3];
        int i, j;
        twin_init(&t, k, NULL);
        hold(&t, q, b, 1.0, 1, 0);
        hold(&t, q, b, 1.0, 500, 1000);
        /* 4 s: specific force = up + 0.83 g horizontal (|f| = 1.3 g), in body axes */
        qd_up(q, up);
        {
            qd_t qi = {q.w, -q.x, -q.y, -q.z}, v = {0, 0.83, 0, 0}, r = qd_mul(qd_mul(qi, v), q); /* R^T e_x 0.83 */
            lin[0] = r.x; lin[1] = r.y; lin[2] = r.z;
        }
        for (j = 0; j < 3; j++) a[j] = up[j] + lin[j];
        for (i = 0; i < 4000; i++) twin_update(&t, b, a, 1000);
        hold(&t, q, b, 1.0, 10000, 1000);
        assert_true(twin_incl(&t, q) < 1.0);
    }
}

static void test_calibration(void **st)
{
    int k;
    (void)st;
    for (k = 0; k < 2; k++) {
        twin_t t;
        qd_t q = qd_axis(0, 1, 0, 15 * D2R);
        double b[3] = {0.5 * D2R, -0.25 * D2R, 1.0 * D2R}, e[3], before[3];
        int32_t r;
        int i;
        twin_init(&t, k, NULL);
        assert_int_equal(twin_cal_finish(&t), IMUQ_AHRS_CAL_NOT_STARTED);
        hold(&t, q, b, 1.0, 1, 0);
        hold(&t, q, b, 1.0, 200, 1000);
        twin_cal_start(&t);
        hold(&t, q, b, 1.0, 5, 1000);
        assert_int_equal(twin_cal_finish(&t), IMUQ_AHRS_CAL_TOO_FEW);
        twin_cal_start(&t);
        hold(&t, q, b, 1.0, 1000, 1000);
        r = twin_cal_finish(&t);
        assert_int_equal(r, 1000);
        twin_bias(&t, e);
        for (i = 0; i < 3; i++) assert_true(fabs(e[i] - b[i]) < 0.002 * D2R);
        /* moving during the window (a 30 deg/s turn): refused, bias unchanged */
        twin_bias(&t, before);
        twin_cal_start(&t);
        for (i = 0; i < 1000; i++) {
            double g[3] = {b[0] + 30 * D2R, b[1], b[2]}, up[3];
            qd_t qq = qd_mul(q, qd_axis(1, 0, 0, 30 * D2R * i * 1e-3));
            qd_up(qq, up);
            twin_update(&t, g, up, 1000);
        }
        assert_int_equal(twin_cal_finish(&t), IMUQ_AHRS_CAL_MOVED);
        twin_bias(&t, e);
        for (i = 0; i < 3; i++) assert_true(fabs(e[i] - before[i]) < 1e-4);
    }
}

/* a smooth tumble without linear acceleration for 60 s: both twins follow the truth's inclination and each
 * other's (heading is unobservable without a magnetometer: the twins' small differences in the learned vertical
 * bias turn it apart, here by < 1 deg in 60 s) */
static void test_twins_agree_on_a_tumble(void **st)
{
    twin_t a, b;
    qd_t q = qd_axis(1, 0, 0, 0.3);
    double worst_ab = 0, worst_t = 0;
    int i;
    (void)st;
    twin_init(&a, 1, NULL);
    twin_init(&b, 0, NULL);
    hold(&a, q, NO_BIAS, 1.0, 1, 0);
    hold(&b, q, NO_BIAS, 1.0, 1, 0);
    for (i = 1; i <= 60000; i++) {
        double t = i * 1e-3, w[3] = {1.5 * sin(0.7 * t), 1.1 * cos(0.5 * t), 0.8 * sin(0.3 * t + 1)}, up[3];
        double qa[4], qb[4], d;
        qd_t dq = qd_axis(w[0], w[1], w[2], sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]) * 1e-3);
        q = qd_mul(q, dq);
        qd_up(q, up);
        twin_update(&a, w, up, 1000);
        twin_update(&b, w, up, 1000);
        if (i % 100 == 0 && i > 3000) {
            twin_quat(&a, qa);
            twin_quat(&b, qb);
            qd_t pb = {qb[0], qb[1], qb[2], qb[3]};
            d = incl_deg(pb, qa[0], qa[1], qa[2], qa[3]);
            if (d > worst_ab) worst_ab = d;
            if (twin_incl(&a, q) > worst_t) worst_t = twin_incl(&a, q);
            if (twin_incl(&b, q) > worst_t) worst_t = twin_incl(&b, q);
            d = 2 * acos(fmin(1.0, fabs(qa[0] * qb[0] + qa[1] * qb[1] + qa[2] * qb[2] + qa[3] * qb[3]))) / D2R;
            assert_true(d < 1.0);
        }
    }
    assert_true(worst_ab < 0.05);
    assert_true(worst_t < 0.1);
}

/* every accepted setting at the ends of its range (and beyond: clamped), with extreme input: no UB (this
 * binary also runs under ASan/UBSan), always a finite unit quaternion */
static void test_settings_extremes_with_extreme_input(void **st)
{
    static const imuq_raw_t raws[] = {{32767, -32768, 32767, -32768, 32767, -32768}, {0, 0, 0, 0, 0, 0},
                                     {-32768, -32768, -32768, 32767, 32767, 32767}, {1, -1, 1, -1, 1, -1},
                                     {0, 0, 2048, 0, 0, 0}, {100, 200, 1900, 5000, -3000, 200}};
    static const uint32_t dts[] = {0, 1, 1000, 100000, 1000000, 0xFFFFFFFFu};
    int combo, i;
    (void)st;
    srand(7);
    for (combo = 0; combo < 6; combo++) {
        imuq_ahrs_settings_t s = IMUQ_AHRS_SETTINGS_DEFAULT;
        imuq_ahrs_q16_t f;
        imuq_ahrs_f32_t g;
        uint32_t *u[] = {&s.tau_acc_us, &s.tau_rest_us, &s.bias_sigma_init_mdps, &s.bias_sigma_motion_mdps,
                         &s.bias_sigma_rest_mdps, &s.bias_walk_mdps, &s.bias_max_mdps, &s.motion_clip_mdps,
                         &s.scale_sigma_init_ppm, &s.scale_walk_ppm, &s.scale_max_ppm, &s.rest_gyro_mdps,
                         &s.rest_accel_mg, &s.rest_time_us, &s.rest_filter_us, &s.recovery_us,
                         &s.inclination_period_us, &s.estimator_period_us, &s.dt_max_us};
        int j;
        for (j = 0; j < (int)(sizeof u / sizeof u[0]); j++) {
            uint32_t v = combo == 0 ? 0u : combo == 1 ? 0xFFFFFFFFu : combo == 2 ? 1u : (uint32_t)rand() * 977u;
            if (combo == 5) v = (j & 1) ? 0xFFFFFFFFu : 0u;
            *u[j] = v;
        }
        s.gyro_range = (imuq_gyro_range_t)(combo & 3);
        s.accel_range = (imuq_accel_range_t)((combo + 1) & 3);
        imuq_ahrs_init_q16(&f, &s);
        imuq_ahrs_init_f32(&g, &s);
        for (i = 0; i < 30000; i++) {
            imuq_raw_t r = raws[(i / 7) % 6];
            uint32_t dt = dts[(i / 3) % 6];
            if (i % 11 == 0) { r.ax = (int16_t)(rand() & 0xFFFF); r.gz = (int16_t)(rand() & 0xFFFF); }
            imuq_ahrs_update_raw_q16(&f, r, dt);
            imuq_ahrs_update_raw_f32(&g, r, dt);
        }
        {
            imuq_quat_q16_t q = imuq_ahrs_get_quat_q16(&f);
            imuq_quat_f32_t p = imuq_ahrs_get_quat_f32(&g);
            double n = (double)q.w * q.w + (double)q.x * q.x + (double)q.y * q.y + (double)q.z * q.z;
            assert_true(fabs(n / 4294967296.0 - 1.0) < 1e-3);
            assert_true(isfinite(p.w) && isfinite(p.x) && isfinite(p.y) && isfinite(p.z));
            assert_true(fabsf(p.w * p.w + p.x * p.x + p.y * p.y + p.z * p.z - 1.0f) < 1e-3f);
            (void)imuq_ahrs_get_euler_q16(&f);
            (void)imuq_ahrs_get_linear_accel_q16(&f);
            (void)imuq_ahrs_get_scale_q16(&f);
        }
    }
}

static void test_getters(void **st)
{
    imuq_ahrs_q16_t f;
    imuq_ahrs_f32_t g;
    imuq_raw_t r = {0, 1024, 1774, 0, 0, 0}; /* 16 g range: up = (0, 0.5, 0.866) */
    imuq_vec3_q16_t v, b = {655, -655, 1310};
    imuq_vec3_f32_t vf;
    (void)st;
    imuq_ahrs_init_q16(&f, NULL);
    imuq_ahrs_update_raw_q16(&f, r, 0);
    v = imuq_ahrs_get_gravity_q16(&f);
    assert_true(abs(v.x) < 40 && abs(v.y - 32768) < 40 && abs(v.z - 56756) < 40);
    v = imuq_ahrs_get_linear_accel_q16(&f);
    assert_true(abs(v.x) < 60 && abs(v.y) < 60 && abs(v.z) < 60);
    imuq_ahrs_set_bias_q16(&f, b);
    v = imuq_ahrs_get_bias_q16(&f);
    assert_true(abs(v.x - b.x) <= 1 && abs(v.y - b.y) <= 1 && abs(v.z - b.z) <= 1);
    v = imuq_ahrs_get_scale_q16(&f);
    assert_true(v.x == 0 && v.y == 0 && v.z == 0);
    imuq_ahrs_init_f32(&g, NULL);
    imuq_ahrs_update_raw_f32(&g, r, 0);
    vf = imuq_ahrs_get_gravity_f32(&g);
    assert_true(fabsf(vf.y - 0.5f) < 1e-3f && fabsf(vf.z - 0.866f) < 1e-3f);
    assert_int_equal(imuq_ahrs_state_size_q16(), sizeof(imuq_ahrs_q16_t));
    assert_int_equal(imuq_ahrs_settings_size(), sizeof(imuq_ahrs_settings_t));
}

/* exact Q16 of a float: v * 2^16 (exact in double), rounded to nearest with ties away from zero (C99 round),
 * saturated to the int32 range; NaN -> 0 (the contract of imuq_ahrs_get_output_f32) */
static int32_t exact_q16(float v, int *inexact)
{
    double x = (double)v * 65536.0, r;
    if (isnan(x)) return 0;
    r = round(x);
    if (r != trunc(x)) (*inexact)++;
    if (r >= 2147483647.0) return INT32_MAX;
    if (r <= -2147483648.0) return INT32_MIN;
    return (int32_t)r;
}

/* imuq_ahrs_get_output_*: the wire outputs of either twin at every sample of a tumble with a gyro bias and a
 * calibration window: the Q16 twin's are its getters' bit for bit, the float twin's its getters' rounded exactly;
 * the flags are what the update returned (the calibrating flag included) */
static void test_output_getters(void **st)
{
    imuq_ahrs_q16_t f;
    imuq_ahrs_f32_t g;
    qd_t q = qd_axis(1, 2, 0, 0.4);
    const double b[3] = {0.8 * D2R, -0.3 * D2R, 0.5 * D2R};
    int i, inexact = 0, calibrating = 0;
    (void)st;
    imuq_ahrs_init_q16(&f, NULL);
    imuq_ahrs_init_f32(&g, NULL);
    for (i = 0; i < 6000; i++) {
        double t = i * 1e-3, w[3] = {0, 0, 0}, up[3], gy[3];
        imuq_raw_t r;
        uint32_t fq, ff;
        imuq_ahrs_output_t oq, of;
        imuq_quat_q16_t qq;
        imuq_vec3_q16_t bq;
        imuq_quat_f32_t qf;
        imuq_vec3_f32_t bf;
        int k;
        if (i >= 2500) {
            w[0] = 1.2 * sin(0.9 * t);
            w[1] = 0.7 * cos(0.4 * t);
            w[2] = 2.0 * sin(0.2 * t + 0.5);
            q = qd_mul(q, qd_axis(w[0], w[1], w[2], sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]) * 1e-3));
        }
        qd_up(q, up);
        for (k = 0; k < 3; k++) gy[k] = (w[k] + b[k]) / D2R * 16.4; /* counts at 2000 dps, 16 g */
        r.ax = (int16_t)lrint(up[0] * 2048); r.ay = (int16_t)lrint(up[1] * 2048); r.az = (int16_t)lrint(up[2] * 2048);
        r.gx = (int16_t)lrint(gy[0]); r.gy = (int16_t)lrint(gy[1]); r.gz = (int16_t)lrint(gy[2]);
        if (i == 300) {
            imuq_ahrs_calibrate_start_q16(&f);
            imuq_ahrs_calibrate_start_f32(&g);
        }
        fq = imuq_ahrs_update_raw_q16(&f, r, i == 0 ? 0u : 1000u);
        ff = imuq_ahrs_update_raw_f32(&g, r, i == 0 ? 0u : 1000u);
        imuq_ahrs_get_output_q16(&f, &oq);
        imuq_ahrs_get_output_f32(&g, &of);
        qq = imuq_ahrs_get_quat_q16(&f);
        bq = imuq_ahrs_get_bias_q16(&f);
        assert_true(oq.q.w == qq.w && oq.q.x == qq.x && oq.q.y == qq.y && oq.q.z == qq.z);
        assert_true(oq.bias.x == bq.x && oq.bias.y == bq.y && oq.bias.z == bq.z);
        assert_true(oq.flags == fq && oq.flags == imuq_ahrs_get_flags_q16(&f));
        qf = imuq_ahrs_get_quat_f32(&g);
        bf = imuq_ahrs_get_bias_f32(&g);
        assert_int_equal(of.q.w, exact_q16(qf.w, &inexact));
        assert_int_equal(of.q.x, exact_q16(qf.x, &inexact));
        assert_int_equal(of.q.y, exact_q16(qf.y, &inexact));
        assert_int_equal(of.q.z, exact_q16(qf.z, &inexact));
        assert_int_equal(of.bias.x, exact_q16(bf.x, &inexact));
        assert_int_equal(of.bias.y, exact_q16(bf.y, &inexact));
        assert_int_equal(of.bias.z, exact_q16(bf.z, &inexact));
        assert_true(of.flags == ff && of.flags == imuq_ahrs_get_flags_f32(&g));
        if (fq & IMUQ_AHRS_FLAG_CALIBRATING) calibrating++;
        if (i == 1299) {
            assert_int_equal(imuq_ahrs_calibrate_finish_q16(&f), 1000);
            assert_int_equal(imuq_ahrs_calibrate_finish_f32(&g), 1000);
        }
    }
    assert_int_equal(calibrating, 1000); /* the window's flags reached the outputs, the last sample's too */
    assert_true(inexact > 1000);         /* rounding was exercised: truncation would have failed */
    /* the float twin's documented ends, through a state no update reaches (the bias is clamped to 30 deg/s):
     * saturation both ways and NaN -> 0 */
    g.x[0] = 1e6f;
    g.x[1] = -1e6f;
    g.x[2] = NAN;
    {
        imuq_ahrs_output_t of;
        imuq_ahrs_get_output_f32(&g, &of);
        assert_int_equal(of.bias.x, INT32_MAX);
        assert_int_equal(of.bias.y, INT32_MIN);
        assert_int_equal(of.bias.z, 0);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_initial_attitude_from_gravity),
        cmocka_unit_test(test_bad_input_outcomes),
        cmocka_unit_test(test_rest_learns_an_uncalibrated_bias),
        cmocka_unit_test(test_bias_beyond_the_limit_is_flagged),
        cmocka_unit_test(test_recovers_from_a_turn_in_a_sample_gap),
        cmocka_unit_test(test_recovers_from_bias_and_sustained_acceleration),
        cmocka_unit_test(test_calibration),
        cmocka_unit_test(test_twins_agree_on_a_tumble),
        cmocka_unit_test(test_settings_extremes_with_extreme_input),
        cmocka_unit_test(test_getters),
        cmocka_unit_test(test_output_getters),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
