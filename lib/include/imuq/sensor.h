/** @file
 * MPU-6050 sensor input: raw int16 counts and full-scale ranges -> internal units, without losing resolution. */
#ifndef IMUQ_SENSOR_H
#define IMUQ_SENSOR_H

#include <stdint.h>
#include "imuq/types.h"

#ifdef __cplusplus
extern "C" {
#endif

/** One sample as the chip reports it: signed counts, chip axes (= body axes). */
typedef struct {
    int16_t ax; /**< accelerometer x, counts */
    int16_t ay; /**< accelerometer y, counts */
    int16_t az; /**< accelerometer z, counts */
    int16_t gx; /**< gyro x, counts */
    int16_t gy; /**< gyro y, counts */
    int16_t gz; /**< gyro z, counts */
} imuq_raw_t;
/** A sample from six counts in the batch functions' row order: ax, ay, az, gx, gy, gz (counts must not be NULL). */
imuq_raw_t imuq_raw_from_counts(const int16_t counts[6]);

/** Gyro full-scale range; the value equals the chip's FS_SEL register field. An out-of-range value is treated as
 * the largest range (2000 dps) by every function here. */
typedef enum {
    IMUQ_GYRO_250DPS = 0,  /**< +-250 deg/s, 131 LSB per deg/s */
    IMUQ_GYRO_500DPS = 1,  /**< +-500 deg/s, 65.5 LSB per deg/s */
    IMUQ_GYRO_1000DPS = 2, /**< +-1000 deg/s, 32.8 LSB per deg/s */
    IMUQ_GYRO_2000DPS = 3  /**< +-2000 deg/s, 16.4 LSB per deg/s */
} imuq_gyro_range_t;
/** Accelerometer full-scale range; the value equals the chip's AFS_SEL register field. An out-of-range value is
 * treated as the largest range (16 g) by every function here. */
typedef enum {
    IMUQ_ACCEL_2G = 0, /**< +-2 g, 16384 LSB per g */
    IMUQ_ACCEL_4G = 1, /**< +-4 g, 8192 LSB per g */
    IMUQ_ACCEL_8G = 2, /**< +-8 g, 4096 LSB per g */
    IMUQ_ACCEL_16G = 3 /**< +-16 g, 2048 LSB per g */
} imuq_accel_range_t;

/* Scale convention (shared with imuq.sim and the firmware): the datasheet's nominal sensitivities (PS-MPU-6000A
 * rev 3.4, section 6.1): gyro 131, 65.5, 32.8, 16.4 LSB per deg/s (FS_SEL 0..3: the counts span +-250.1 .. +-1998
 * deg/s), accel 16384, 8192, 4096, 2048 LSB per g, g = 9.80665 m/s^2. (Full scale / 32768 would be 0.05..0.1 % off
 * the chip's nominal gain: 0.35 deg on every 360 deg flip at 2000 dps.) */
/** Standard gravity, m/s^2 (a double constant): the g of the accelerometer conversions. */
#define IMUQ_GRAVITY_MS2 9.80665
/** Nominal range in deg/s: 250, 500, 1000, 2000 (out-of-range value: 2000). */
uint32_t imuq_gyro_range_dps(imuq_gyro_range_t range);
/** Sensitivity x 10 in LSB per deg/s: 1310, 655, 328, 164 (out-of-range value: 164). */
uint32_t imuq_gyro_lsb_per_dps_x10(imuq_gyro_range_t range);
/** Sensitivity in LSB per g: 16384, 8192, 4096, 2048 (out-of-range value: 2048). */
uint32_t imuq_accel_lsb_per_g(imuq_accel_range_t range);

/** High-precision angular rate of the integer path: "rate25" = rad/s x 2^25 (range +-64 rad/s, resolution
 * 3.0e-8 rad/s = 1.7e-6 deg/s). One gyro count is 4470.5 (250 dps) .. 35709.5 (2000 dps) rate25 LSB, so the
 * conversion keeps the sensor's full resolution. */
typedef struct {
    int32_t x; /**< rate about x, rad/s x 2^25 */
    int32_t y; /**< rate about y, rad/s x 2^25 */
    int32_t z; /**< rate about z, rad/s x 2^25 */
} imuq_rate25_t;
#define IMUQ_RATE25_ONE 33554432 /**< 1 rad/s in rate25 (2^25) */

/** Scale of the conversion: rad/s per count x 2^40 = (pi/180) / (LSB per deg/s) x 2^40, correctly rounded (relative
 * error < 4e-9); out-of-range value: the 2000 dps scale. */
int32_t imuq_gyro_scale(imuq_gyro_range_t range);
/** counts -> rate25: round(counts * scale / 2^15), ties away from zero; exact to 0.5 LSB (never overflows). */
int32_t imuq_gyro_to_rate25(int16_t counts, imuq_gyro_range_t range);
/** The gyro counts gx, gy, gz of raw -> rate25, per axis as imuq_gyro_to_rate25. */
imuq_rate25_t imuq_gyro_raw_to_rate25(imuq_raw_t raw, imuq_gyro_range_t range);
/** rate25 -> Q16 rad/s: round(rate25 / 2^9), ties away from zero (exact range: never saturates). */
imuq_q16_t imuq_rate25_to_q16(int32_t rate25);
/** Accel counts -> g in Q16.16: exact (counts * 65536 / sensitivity, a power of two). */
imuq_q16_t imuq_accel_to_g_q16(int16_t counts, imuq_accel_range_t range);
/** The accelerometer counts ax, ay, az of raw -> g in Q16.16, per axis as imuq_accel_to_g_q16 (exact). */
imuq_vec3_q16_t imuq_accel_raw_to_g_q16(imuq_raw_t raw, imuq_accel_range_t range);

/* Float path (sensor_f32.c): counts -> SI. */
/** Gyro counts -> rad/s: counts times the float of (pi/180) / (LSB per deg/s) (one float rounding each). */
float imuq_gyro_to_rads_f32(int16_t counts, imuq_gyro_range_t range);
/** Accel counts -> m/s^2: counts times (float)IMUQ_GRAVITY_MS2 / (LSB per g). */
float imuq_accel_to_ms2_f32(int16_t counts, imuq_accel_range_t range);
/** The gyro counts gx, gy, gz of raw -> rad/s, per axis as imuq_gyro_to_rads_f32. */
imuq_vec3_f32_t imuq_gyro_raw_to_rads_f32(imuq_raw_t raw, imuq_gyro_range_t range);
/** The accelerometer counts ax, ay, az of raw -> m/s^2, per axis as imuq_accel_to_ms2_f32. */
imuq_vec3_f32_t imuq_accel_raw_to_ms2_f32(imuq_raw_t raw, imuq_accel_range_t range);

#ifdef __cplusplus
}
#endif

#endif
