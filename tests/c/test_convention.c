/* convention.h under the sanitizers: every convention and mounting (and values outside the enums) on extreme and
 * random inputs, with exact checks that need no reference library: from(to(q)) returns q within 1 LSB (unit
 * quaternions), the NED / NWU images of the identity, saturation at the Q16 limits, the raw remap of -32768. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>

#include <cmocka.h>

#include "imuq/convention.h"
#include "imuq/q16.h"
#include "imuq/quat_q16.h"

#define TEST_RNG_SEED 0x2468ace1u
#include "test_rng.h"

static int32_t rnd_i32(void) { return (int32_t)(rnd() & 0x7fffffffu) - (int32_t)(rnd() & 1u) * 0x7fffffff; }

static void test_identity_images(void **state)
{
    const imuq_quat_q16_t id = {IMUQ_Q16_ONE, 0, 0, 0};
    imuq_quat_q16_t q;
    (void)state;
    q = imuq_quat_to_convention_q16(id, IMUQ_CONVENTION_NED); /* facing east in NED: yaw +90 deg */
    assert_int_equal(q.w, 46341); assert_int_equal(q.x, 0); assert_int_equal(q.y, 0); assert_int_equal(q.z, 46341);
    q = imuq_quat_to_convention_q16(id, IMUQ_CONVENTION_NWU); /* yaw -90 deg */
    assert_int_equal(q.w, 46341); assert_int_equal(q.z, -46341);
    q = imuq_quat_to_convention_q16(id, IMUQ_CONVENTION_ENU);
    assert_int_equal(q.w, IMUQ_Q16_ONE);
    q = imuq_quat_to_convention_q16(id, (imuq_convention_t)42); /* outside the enum: ENU */
    assert_int_equal(q.w, IMUQ_Q16_ONE); assert_int_equal(q.z, 0);
}

static void test_roundtrip_unit(void **state)
{
    int i, c;
    (void)state;
    for (i = 0; i < 20000; ++i) {
        imuq_quat_q16_t q = {(imuq_q16_t)(rnd() % 131073u) - 65536, (imuq_q16_t)(rnd() % 131073u) - 65536,
                        (imuq_q16_t)(rnd() % 131073u) - 65536, (imuq_q16_t)(rnd() % 131073u) - 65536};
        for (c = 0; c < 3; ++c) {
            const imuq_quat_q16_t r = imuq_quat_from_convention_q16(imuq_quat_to_convention_q16(q, (imuq_convention_t)c),
                                                               (imuq_convention_t)c);
            /* two roundings of at most 1/2 LSB, the second scaled by 1/sqrt2 * sqrt2 terms: within 1 LSB */
            assert_true(labs((long)r.w - q.w) <= 1 && labs((long)r.x - q.x) <= 1);
            assert_true(labs((long)r.y - q.y) <= 1 && labs((long)r.z - q.z) <= 1);
        }
    }
}

static void test_extremes_saturate(void **state)
{
    const imuq_q16_t ext[] = {IMUQ_Q16_MIN, IMUQ_Q16_MIN + 1, -1, 0, 1, IMUQ_Q16_MAX - 1, IMUQ_Q16_MAX};
    const size_t n = sizeof ext / sizeof ext[0];
    size_t a, b;
    int c, m;
    (void)state;
    for (a = 0; a < n; ++a) {
        for (b = 0; b < n; ++b) {
            const imuq_quat_q16_t q = {ext[a], ext[b], ext[b], ext[a]};
            const imuq_vec3_q16_t v = {ext[a], ext[b], ext[a]};
            for (c = -1; c < 4; ++c) {
                const imuq_quat_q16_t t = imuq_quat_to_convention_q16(q, (imuq_convention_t)c);
                const imuq_quat_q16_t f = imuq_quat_from_convention_q16(q, (imuq_convention_t)c);
                (void)imuq_convention_euler_q16(q, (imuq_convention_t)c);
                (void)imuq_earth_to_convention_q16(v, (imuq_convention_t)c);
                (void)imuq_body_to_convention_q16(v, (imuq_convention_t)c);
                (void)t;
                (void)f;
            }
            for (m = -1; m <= (int)IMUQ_MOUNT_COUNT; ++m) {
                const imuq_vec3_q16_t r = imuq_mount_remap_q16(v, (imuq_mount_t)m);
                (void)r;
                (void)imuq_mount_quat_q16((imuq_mount_t)m);
            }
        }
    }
    {   /* (IMUQ_Q16_MAX + IMUQ_Q16_MAX) / sqrt2 = 1.414 * IMUQ_Q16_MAX: saturates; -IMUQ_Q16_MIN saturates to IMUQ_Q16_MAX */
        const imuq_quat_q16_t q = {IMUQ_Q16_MAX, 0, 0, IMUQ_Q16_MAX};
        const imuq_quat_q16_t t = imuq_quat_to_convention_q16(q, IMUQ_CONVENTION_NED);
        const imuq_vec3_q16_t v = {0, 0, IMUQ_Q16_MIN};
        assert_int_equal(t.w, IMUQ_Q16_MAX);
        assert_int_equal(imuq_earth_to_convention_q16(v, IMUQ_CONVENTION_NED).z, IMUQ_Q16_MAX);
    }
    for (a = 0; a < 100000; ++a) {
        const imuq_quat_q16_t q = {rnd_i32(), rnd_i32(), rnd_i32(), rnd_i32()};
        const int32_t arr[8] = {q.w, q.x, q.y, q.z, q.z, q.y, q.x, q.w};
        int32_t out[8];
        c = (int)(rnd() % 3u);
        assert_int_equal(imuq_quat_to_convention_run_q16(arr, 2, (imuq_convention_t)c, out), 2);
        assert_int_equal(out[0], imuq_quat_to_convention_q16(q, (imuq_convention_t)c).w);
    }
}

static void test_raw_remap(void **state)
{
    const imuq_raw_t r = {INT16_MIN, 2, 3, INT16_MIN, 5, INT16_MAX};
    imuq_raw_t o;
    int m;
    (void)state;
    o = imuq_mount_remap_raw(r, IMUQ_MOUNT_NXNYPZ);
    assert_int_equal(o.ax, INT16_MAX); assert_int_equal(o.ay, -2); assert_int_equal(o.gx, INT16_MAX);
    o = imuq_mount_remap_raw(r, IMUQ_MOUNT_PZPXPY); /* body x = sensor z, y = sensor x, z = sensor y */
    assert_int_equal(o.ax, 3); assert_int_equal(o.ay, INT16_MIN); assert_int_equal(o.az, 2);
    assert_int_equal(o.gx, INT16_MAX); assert_int_equal(o.gy, INT16_MIN); assert_int_equal(o.gz, 5);
    for (m = -3; m < 30; ++m) (void)imuq_mount_remap_raw(r, (imuq_mount_t)m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_identity_images),
        cmocka_unit_test(test_roundtrip_unit),
        cmocka_unit_test(test_extremes_saturate),
        cmocka_unit_test(test_raw_remap),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
