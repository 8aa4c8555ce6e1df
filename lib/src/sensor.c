/* MPU-6050 sensor input, integer path: counts -> rate25 (rad/s x 2^25) and g in Q16, full resolution kept. */
#include "imuq/sensor.h"
#include "fixed.h"

static unsigned gyro_index(imuq_gyro_range_t r) { return (unsigned)r <= 3u ? (unsigned)r : 3u; }
static unsigned accel_index(imuq_accel_range_t r) { return (unsigned)r <= 3u ? (unsigned)r : 3u; }

imuq_raw_t imuq_raw_from_counts(const int16_t counts[6])
{
    imuq_raw_t r;
    r.ax = counts[0]; r.ay = counts[1]; r.az = counts[2];
    r.gx = counts[3]; r.gy = counts[4]; r.gz = counts[5];
    return r;
}

uint32_t imuq_gyro_range_dps(imuq_gyro_range_t range)
{
    return 250u << gyro_index(range);
}

uint32_t imuq_gyro_lsb_per_dps_x10(imuq_gyro_range_t range)
{
    static const uint16_t lsb_x10[4] = {1310u, 655u, 328u, 164u};
    return lsb_x10[gyro_index(range)];
}

uint32_t imuq_accel_lsb_per_g(imuq_accel_range_t range)
{
    return 16384u >> accel_index(range);
}

int32_t imuq_gyro_scale(imuq_gyro_range_t range)
{
    /* round(pi/180 / lsb_per_dps * 2^40), computed once offline; checked against exact arithmetic in tests. */
    static const int32_t scale[4] = {146489298, 292978596, 585063966, 1170127931};
    return scale[gyro_index(range)];
}

/* round(counts scale / 2^15), ties away from zero (fx_mulr), for a scale in [0, 2^31). Where there is no 32x32 ->
 * 64 multiply (ARMv6-M, AVR) from two 32-bit products: with u = |counts| <= 2^15 and scale = 2^16 sh + sl,
 * u scale / 2^15 = 2 u sh + u sl / 2^15, so the rounded magnitude is 2 u sh + floor((u sl + 2^14) / 2^15)
 * (u sh < 2^30, u sl + 2^14 < 2^31: no overflow; the sum < 2^31 as u scale < 2^46); elsewhere fx_mulr. */
#if defined(__ARM_ARCH_6M__) || defined(__AVR__)
static int32_t counts_mulr15(int16_t counts, int32_t scale)
{
    uint32_t u = fx_uabs(counts), sh = (uint32_t)scale >> 16, sl = (uint32_t)scale & 0xFFFFu;
    uint32_t m = 2u * u * sh + ((u * sl + (UINT32_C(1) << 14)) >> 15);
    return counts < 0 ? -(int32_t)m : (int32_t)m;
}
#else
FX_INLINE int32_t counts_mulr15(int16_t counts, int32_t scale) { return fx_mulr(counts, scale, 15); }
#endif

int32_t imuq_gyro_to_rate25(int16_t counts, imuq_gyro_range_t range)
{
    return counts_mulr15(counts, imuq_gyro_scale(range));
}

imuq_rate25_t imuq_gyro_raw_to_rate25(imuq_raw_t raw, imuq_gyro_range_t range)
{
    imuq_rate25_t r;
    int32_t s = imuq_gyro_scale(range);
    r.x = counts_mulr15(raw.gx, s);
    r.y = counts_mulr15(raw.gy, s);
    r.z = counts_mulr15(raw.gz, s);
    return r;
}

imuq_q16_t imuq_rate25_to_q16(int32_t rate25) { return fx_round32(rate25, 9); }

imuq_q16_t imuq_accel_to_g_q16(int16_t counts, imuq_accel_range_t range)
{
    /* 65536 / lsb_per_g = 4 << index: a multiplication, never a shift of a negative value. */
    return (imuq_q16_t)counts * (imuq_q16_t)(4 << accel_index(range));
}

imuq_vec3_q16_t imuq_accel_raw_to_g_q16(imuq_raw_t raw, imuq_accel_range_t range)
{
    imuq_vec3_q16_t v;
    v.x = imuq_accel_to_g_q16(raw.ax, range);
    v.y = imuq_accel_to_g_q16(raw.ay, range);
    v.z = imuq_accel_to_g_q16(raw.az, range);
    return v;
}
