/* Tests of the gyro integrators (integrate_q16 / integrate_f32): exact constant-rate rotation, residue carrying,
 * dt = 0, long and clamped steps, zero initial quaternion. References are float64 closed forms. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <math.h>

#include <cmocka.h>

#include "imuq/imuq.h"
#include "../../lib/src/fixed.h" /* fx_udiv3_mul: the integrator's division by 3 on cores without a divider */

static double angle_q30(const int32_t q[4], double w, double x, double y, double z)
{
    double a[4] = {q[0] / 1073741824.0, q[1] / 1073741824.0, q[2] / 1073741824.0, q[3] / 1073741824.0};
    double d = fabs(a[0] * w + a[1] * x + a[2] * y + a[3] * z);
    double n = sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2] + a[3] * a[3]);
    d /= n;
    if (d > 1.0) d = 1.0;
    return 2.0 * acos(d) * 180.0 / 3.14159265358979323846;
}

/* the integrator's quotient by 3 without a divide instruction (fixed.h fx_udiv3_mul, used on ARMv6-M and AVR)
 * equals the division for every uint32_t */
static void test_udiv3_exact(void **st)
{
    uint32_t x = 0;
    (void)st;
    do {
        if (fx_udiv3_mul(x) != x / 3u) fail_msg("fx_udiv3_mul(%lu) = %lu", (unsigned long)x, (unsigned long)fx_udiv3_mul(x));
        x++;
    } while (x != 0);
}

static void test_slow_rotation_not_lost(void **st)
{
    /* 0.01 deg/s about z at 1 kHz for 10 s: each step moves the quaternion by ~94 Q30 LSB and ~0.006 Q16 LSB --
     * a naive Q16 integrator would not move at all. */
    imuq_integrate_q16_t s;
    imuq_rate25_t r = {0, 0, (int32_t)lround(0.01 * 3.14159265358979323846 / 180.0 * 33554432.0)};
    double rate = r.z / 33554432.0, th;
    int32_t q[4];
    int i;
    (void)st;
    imuq_integrate_init_q16(&s, imuq_quat_identity_q16());
    for (i = 0; i < 10000; i++) imuq_integrate_step_q16(&s, r, 1000);
    imuq_integrate_get_q30_q16(&s, q);
    th = rate * 10.0;
    assert_true(angle_q30(q, cos(th / 2), 0, 0, sin(th / 2)) < 1e-5);
}

static void test_dt_zero_and_long_steps(void **st)
{
    imuq_integrate_q16_t a, b;
    imuq_rate25_t r = {33554432, -16777216, 8388608}; /* (1, -0.5, 0.25) rad/s */
    int32_t qa[4], qb[4];
    double n, th, u[3];
    int i;
    (void)st;
    imuq_integrate_init_q16(&a, imuq_quat_identity_q16());
    assert_int_equal(imuq_integrate_step_q16(&a, r, 0), 0);
    imuq_integrate_get_q30_q16(&a, qa);
    assert_int_equal(qa[0], 1 << 30);
    assert_int_equal(qa[1], 0);
    /* one 250 ms step (split internally) equals the closed form */
    imuq_integrate_init_q16(&b, imuq_quat_identity_q16());
    imuq_integrate_step_q16(&b, r, 250000);
    imuq_integrate_get_q30_q16(&b, qb);
    n = sqrt(1.0 + 0.25 + 0.0625);
    th = n * 0.25;
    u[0] = 1.0 / n; u[1] = -0.5 / n; u[2] = 0.25 / n;
    assert_true(angle_q30(qb, cos(th / 2), sin(th / 2) * u[0], sin(th / 2) * u[1], sin(th / 2) * u[2]) < 1e-4);
    /* huge dt clamps to 1 s */
    imuq_integrate_init_q16(&a, imuq_quat_identity_q16());
    assert_int_equal(imuq_integrate_step_q16(&a, r, 0xFFFFFFFFu), IMUQ_INTEGRATE_Q16_MAX_DT_US);
    imuq_integrate_get_q30_q16(&a, qa);
    th = n * 1.0;
    assert_true(angle_q30(qa, cos(th / 2), sin(th / 2) * u[0], sin(th / 2) * u[1], sin(th / 2) * u[2]) < 1e-4);
    for (i = 0; i < 4; i++) assert_true(qa[i] <= (1 << 30) + 64 && qa[i] >= -(1 << 30) - 64);
}

static void test_init_normalises(void **st)
{
    imuq_integrate_q16_t s;
    imuq_quat_q16_t z = {0, 0, 0, 0}, big = {3 * 65536, 0, 4 * 65536, 0}, g;
    imuq_integrate_f32_t f;
    imuq_quat_f32_t nanq = {NAN, 0.0f, 0.0f, 0.0f};
    (void)st;
    imuq_integrate_init_q16(&s, z);
    g = imuq_integrate_get_q16(&s);
    assert_int_equal(g.w, 65536);
    imuq_integrate_init_q16(&s, big);
    g = imuq_integrate_get_q16(&s);
    assert_true(abs(g.w - 39322) <= 1 && abs(g.y - 52429) <= 1);
    imuq_integrate_init_f32(&f, nanq);
    assert_true(f.q.w == 1.0f && f.q.x == 0.0f);
}

static void test_f32_bad_rate_ignored(void **st)
{
    imuq_integrate_f32_t f;
    imuq_quat_f32_t id = {1.0f, 0.0f, 0.0f, 0.0f};
    imuq_vec3_f32_t bad = {NAN, 0.0f, 0.0f}, inf = {0.0f, INFINITY, 0.0f};
    (void)st;
    imuq_integrate_init_f32(&f, id);
    assert_int_equal(imuq_integrate_step_f32(&f, bad, 1000), 0);
    assert_int_equal(imuq_integrate_step_f32(&f, inf, 1000), 0);
    assert_true(f.q.w == 1.0f && f.q.x == 0.0f && f.q.y == 0.0f && f.q.z == 0.0f);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_udiv3_exact),
        cmocka_unit_test(test_slow_rotation_not_lost),
        cmocka_unit_test(test_dt_zero_and_long_steps),
        cmocka_unit_test(test_init_normalises),
        cmocka_unit_test(test_f32_bad_rate_ignored),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
