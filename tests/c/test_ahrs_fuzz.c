/* Randomised runs of both filter twins over the whole accepted input and settings space (deterministic xorshift
 * streams): random settings (defaults, range ends, any 32-bit value: the library clamps them), inputs from still
 * to anything (full-range integers, saturating rates, NaN/Inf/huge floats), dt from 0 to 2^32 - 1, calibration
 * and set_bias at random moments. Under `make test-c-san` (ASan + UBSan, no recovery) any undefined behaviour
 * fails; in both builds the output must stay a finite unit quaternion and the getters finite. */
#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <string.h>
#include <cmocka.h>

#include "imuq/imuq.h"

#include "test_rng.h" /* rng_state is set by each test */
static int32_t rr(int32_t lo, int32_t hi)
{
    return (int32_t)((uint32_t)lo + rnd() % ((uint32_t)hi - (uint32_t)lo + 1u));
}
static int32_t any32(void) { return (int32_t)(rnd() >> (rnd() % 32u)) * ((rnd() & 1u) ? 1 : -1); }

static void random_settings(imuq_ahrs_settings_t *s, int k)
{
    uint32_t *w[] = {&s->tau_acc_us, &s->tau_rest_us, &s->bias_sigma_init_mdps, &s->bias_sigma_motion_mdps,
                     &s->bias_sigma_rest_mdps, &s->bias_walk_mdps, &s->bias_max_mdps, &s->motion_clip_mdps,
                     &s->scale_sigma_init_ppm, &s->scale_walk_ppm, &s->scale_max_ppm, &s->rest_gyro_mdps,
                     &s->rest_accel_mg, &s->rest_time_us, &s->rest_filter_us, &s->recovery_us,
                     &s->inclination_period_us, &s->estimator_period_us, &s->dt_max_us};
    size_t i;
    imuq_ahrs_settings_default(s);
    if (k == 0) return;
    s->gyro_range = (imuq_gyro_range_t)(rnd() % 4u);
    s->accel_range = (imuq_accel_range_t)(rnd() % 4u);
    for (i = 0; i < sizeof w / sizeof w[0]; i++) {
        switch (rnd() % 4u) {
        case 0: *w[i] = rnd(); break;                            /* anything: clamped by the library */
        case 1: *w[i] = rnd() % (1u + rnd() % 100000000u); break; /* small to large */
        case 2: *w[i] = (rnd() & 1u) ? 0u : UINT32_MAX; break;   /* the ends */
        default: break;                                          /* the default */
        }
    }
}

/* one sample of the current mode: gyro rad/s, accelerometer g */
static void random_sample(int mode, double g[3], double a[3])
{
    int i;
    switch (mode) {
    case 0: /* still, with noise */
        for (i = 0; i < 3; i++) { g[i] = rr(-1000, 1000) * 1e-5; a[i] = rr(-300, 300) * 1e-5; }
        a[2] += 1.0;
        break;
    case 1: /* smooth motion */
        for (i = 0; i < 3; i++) { g[i] += rr(-1000, 1000) * 1e-3; a[i] += rr(-1000, 1000) * 1e-4; }
        for (i = 0; i < 3; i++) { if (fabs(g[i]) > 30.0) g[i] = 0.0; if (fabs(a[i]) > 12.0) a[i] = 0.5; }
        break;
    case 2: /* fast rotation, large accelerations */
        for (i = 0; i < 3; i++) { g[i] = rr(-40000, 40000) * 1e-3; a[i] = rr(-30000, 30000) * 1e-3; }
        break;
    case 3: /* near-zero accelerometer */
        for (i = 0; i < 3; i++) { g[i] = rr(-100, 100) * 1e-3; a[i] = rr(-100, 100) * 1e-6; }
        break;
    case 4: /* upside down, tiny rates */
        for (i = 0; i < 3; i++) { g[i] = rr(-100, 100) * 1e-6; a[i] = rr(-10, 10) * 1e-6; }
        a[2] -= 1.0;
        break;
    default: /* anything at all */
        for (i = 0; i < 3; i++) { g[i] = any32() / 65536.0; a[i] = any32() / 65536.0; }
        break;
    }
}

static uint32_t random_dt(void)
{
    uint32_t r = rnd() % 64u;
    return r < 40u ? 1000u + rnd() % 50u : r < 50u ? rnd() % 12000u : r < 53u ? 0u : r < 56u ? rnd()
           : r < 60u ? 5000u + rnd() % 200000u : 1u + rnd() % 20u;
}

/* v rounded toward zero into int32, saturating */
static int32_t sat_i32(double v)
{
    return (int32_t)(v < -2147483648.0 ? -2147483648.0 : (v > 2147483647.0 ? 2147483647.0 : v));
}

static void check_q16(const imuq_ahrs_q16_t *f)
{
    imuq_quat_q16_t q = imuq_ahrs_get_quat_q16(f);
    double n = sqrt((double)q.w * q.w + (double)q.x * q.x + (double)q.y * q.y + (double)q.z * q.z) / 65536.0;
    assert_true(fabs(n - 1.0) < 1e-3);
    (void)imuq_ahrs_get_gravity_q16(f);
    (void)imuq_ahrs_get_linear_accel_q16(f);
    (void)imuq_ahrs_get_bias_q16(f);
    (void)imuq_ahrs_get_scale_q16(f);
}

static void check_f32(const imuq_ahrs_f32_t *f)
{
    imuq_quat_f32_t q = imuq_ahrs_get_quat_f32(f);
    imuq_vec3_f32_t v[4];
    int i;
    double n = sqrt((double)q.w * q.w + (double)q.x * q.x + (double)q.y * q.y + (double)q.z * q.z);
    assert_true(fabs(n - 1.0) < 1e-3);
    v[0] = imuq_ahrs_get_gravity_f32(f);
    v[1] = imuq_ahrs_get_linear_accel_f32(f);
    v[2] = imuq_ahrs_get_bias_f32(f);
    v[3] = imuq_ahrs_get_scale_f32(f);
    for (i = 0; i < 4; i++) assert_true(isfinite(v[i].x) && isfinite(v[i].y) && isfinite(v[i].z));
}

static void test_random_runs_q16(void **st)
{
    int k, i;
    (void)st;
    rng_state = 2463534242u;
    for (k = 0; k < 200; k++) {
        imuq_ahrs_settings_t s;
        imuq_ahrs_q16_t f;
        double g[3] = {0, 0, 0}, a[3] = {0, 0, 1};
        int mode = 0;
        random_settings(&s, k);
        imuq_ahrs_init_q16(&f, &s);
        for (i = 0; i < 4000; i++) {
            if (i % 250 == 0) mode = (int)(rnd() % 6u);
            random_sample(mode, g, a);
            if (rnd() % 2000u == 0) imuq_ahrs_calibrate_start_q16(&f);
            if (rnd() % 1000u == 0) (void)imuq_ahrs_calibrate_finish_q16(&f);
            if (rnd() % 3000u == 0) {
                imuq_vec3_q16_t b = {any32(), any32(), any32()};
                imuq_ahrs_set_bias_q16(&f, b);
            }
            if (mode == 5 && (rnd() & 1u)) { /* the raw path with any counts, the range ends included */
                int16_t c[6];
                int j;
                for (j = 0; j < 6; j++)
                    c[j] = (int16_t)(rnd() % 5u == 0 ? ((rnd() & 1u) ? 32767 : -32768) : rr(-3000, 3000));
                (void)imuq_ahrs_update_raw_q16(&f, imuq_raw_from_counts(c), random_dt());
            } else {
                imuq_rate25_t r;
                imuq_vec3_q16_t v;
                r.x = sat_i32(g[0] * IMUQ_RATE25_ONE);
                r.y = sat_i32(g[1] * IMUQ_RATE25_ONE);
                r.z = sat_i32(g[2] * IMUQ_RATE25_ONE);
                if (mode == 5) { r.x = any32(); r.y = any32(); r.z = any32(); }
                v.x = sat_i32(a[0] * 65536.0);
                v.y = sat_i32(a[1] * 65536.0);
                v.z = sat_i32(a[2] * 65536.0);
                (void)imuq_ahrs_update_q16(&f, r, v, random_dt());
            }
            check_q16(&f);
        }
    }
}

static float any_float(void)
{
    switch (rnd() % 8u) {
    case 0: return NAN;
    case 1: return (rnd() & 1u) ? INFINITY : -INFINITY;
    case 2: return (float)any32() * 1e30f;
    case 3: return 0.0f;
    default: return (float)any32() / 65536.0f;
    }
}

static void test_random_runs_f32(void **st)
{
    int k, i;
    (void)st;
    rng_state = 88172645u;
    for (k = 0; k < 200; k++) {
        imuq_ahrs_settings_t s;
        imuq_ahrs_f32_t f;
        double g[3] = {0, 0, 0}, a[3] = {0, 0, 1};
        int mode = 0;
        random_settings(&s, k);
        imuq_ahrs_init_f32(&f, &s);
        for (i = 0; i < 4000; i++) {
            imuq_vec3_f32_t r, v;
            if (i % 250 == 0) mode = (int)(rnd() % 6u);
            random_sample(mode, g, a);
            if (rnd() % 2000u == 0) imuq_ahrs_calibrate_start_f32(&f);
            if (rnd() % 1000u == 0) (void)imuq_ahrs_calibrate_finish_f32(&f);
            if (rnd() % 3000u == 0) {
                imuq_vec3_f32_t b = {any_float(), any_float(), any_float()};
                imuq_ahrs_set_bias_f32(&f, b);
            }
            r.x = (float)g[0]; r.y = (float)g[1]; r.z = (float)g[2];
            v.x = (float)a[0]; v.y = (float)a[1]; v.z = (float)a[2];
            if (mode == 5) { r.x = any_float(); r.y = any_float(); r.z = any_float();
                             v.x = any_float(); v.y = any_float(); v.z = any_float(); }
            (void)imuq_ahrs_update_f32(&f, r, v, random_dt());
            check_f32(&f);
        }
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_random_runs_q16),
        cmocka_unit_test(test_random_runs_f32),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
