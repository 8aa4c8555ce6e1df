/* app: the portable firmware application: sensor bring-up, the per-sample loop (burst read -> filter -> frames),
 * output decimation, status, host commands, gyro-bias calibration. Touches no register (hal.h only). */
#ifndef IMUQ_FW_APP_H
#define IMUQ_FW_APP_H

#include <stdbool.h>
#include <stdint.h>

#include "link.h"
#include "mpu6050.h"
#include "qmc5883l.h"
#include "imuq/convention.h"
#include "imuq/magcal.h"
#include "imuq/version.h"

/* The filter twin, chosen at build time: IMUQ_FW_ARITH_F32 selects the float one (the stm32f411's default: it has an
 * FPU); the default, and the only choice on a Cortex-M0, is the Q16 one. FW_AHRS(update_raw) names
 * imuq_ahrs_update_raw_q16 or imuq_ahrs_update_raw_f32, and so on for every call. */
#ifdef IMUQ_FW_ARITH_F32
#if defined(__ARM_ARCH_6M__)
#error "IMUQ_FW_ARITH_F32 on a Cortex-M0: the M0 board runs the Q16 filter only"
#endif
#include "imuq/ahrs_f32.h"
#include "imuq/heading_f32.h"
#define FW_AHRS(fn) imuq_ahrs_##fn##_f32
#define FW_HEADING(fn) imuq_heading_##fn##_f32
typedef imuq_ahrs_f32_t fw_ahrs_t;
typedef imuq_heading_f32_t fw_heading_t;
typedef imuq_magcal_f32_t fw_magcal_t;
#define FW_ARITH IMUQ_ARITH_F32
#else
#include "imuq/ahrs_q16.h"
#include "imuq/heading_q16.h"
#define FW_AHRS(fn) imuq_ahrs_##fn##_q16
#define FW_HEADING(fn) imuq_heading_##fn##_q16
typedef imuq_ahrs_q16_t fw_ahrs_t;
typedef imuq_heading_q16_t fw_heading_t;
typedef imuq_magcal_q16_t fw_magcal_t;
#define FW_ARITH IMUQ_ARITH_Q16
#endif

/* The magnetometer (a QMC5883L beside the MPU-6050): FW_MAG 1 (the default) reads it when it answers at boot and
 * runs 9-axis (the heading module); a board that answers nothing at 0x0D runs 6-axis and says so in HELLO. FW_MAG 0
 * builds without it (no driver, no heading module: the qemu-m0 product image, whose 32 KB budget the heading module
 * does not fit beside the simulated MPU-6050, mk/firmware.mk); HELLO then says "none" as well. */
#ifndef FW_MAG
#define FW_MAG 1
#endif

/* HELLO's firmware version bytes: the release version of lib/include/imuq/version.h */
#define FW_VERSION_MAJOR IMUQ_VERSION_MAJOR
#define FW_VERSION_MINOR IMUQ_VERSION_MINOR
#define FW_VERSION_PATCH IMUQ_VERSION_PATCH

/* Build-time defaults (override with -D). */
#ifndef FW_OUTPUT_RATE_HZ
#define FW_OUTPUT_RATE_HZ 100u /* orientation frames per second at boot */
#endif
#ifndef FW_DEFAULT_FRAMES
#define FW_DEFAULT_FRAMES (IMUQ_SEL_ORIENTATION | IMUQ_SEL_RAW | IMUQ_SEL_STATUS | IMUQ_SEL_TEXT)
#endif
#ifndef FW_BOOT_CAL_MS
#define FW_BOOT_CAL_MS 1000u /* boot gyro-bias calibration window; the bias is kept only if still throughout */
#endif
#ifndef FW_CAL_DEFAULT_MS
#define FW_CAL_DEFAULT_MS FW_BOOT_CAL_MS /* CALIBRATE with duration 0 (PROTOCOL.md: 0 = device default) */
#endif
#ifndef FW_TEXT_MODE
#define FW_TEXT_MODE 0
#endif
#ifndef FW_CAL_SETTLE_MS
#define FW_CAL_SETTLE_MS 50u /* samples this long after a bring-up stay out of the boot calibration: the gyro's
                                30 ms zero-rate settling (MPU6050_GYRO_SETTLE_US) plus margin for the DLPF */
#endif
#ifndef FW_CMDS_PER_PASS
#define FW_CMDS_PER_PASS 2u /* commands handled between two samples at most (a flood must not delay the samples) */
#endif
#ifndef FW_DRDY_TIMEOUT_MS
#define FW_DRDY_TIMEOUT_MS 100u /* no data-ready for this long after a bring-up or a sample: INT is not arriving */
#endif
#ifndef FW_MOUNT
#define FW_MOUNT IMUQ_MOUNT_PXPYPZ /* how the IMU sits on the board: one of the 24 IMUQ_MOUNT_* of imuq/convention.h
                                      (body x, y, z as signed sensor axes); the raw counts are remapped to body axes
                                      right after the read, before the RAW frames and the filter */
#endif

/* Per-sample cost, in hal_ticks() (benchmark builds read it). */
typedef struct {
    uint32_t samples;
    uint32_t read, filter, frame; /* sums of ticks */
} app_cost_t;

/* The magnetometer beside the MPU-6050 (a QMC5883L at 0x0D, polled at its own rate): found or not at boot. */
typedef struct {
    qmc5883l_t dev;
    qmc5883l_config_t cfg;
    bool present;         /* answered with its chip id at boot: the device runs 9-axis */
    uint8_t sensor;       /* IMUQ_SENSOR_* of its last access */
    uint32_t num, den;    /* counts -> uT */
    uint32_t period_us;   /* output data period */
    uint32_t next_poll_us; /* polled from this sample time on, each sample, until a reading comes */
    uint32_t last_t_us;   /* time of the last reading given to the heading filter */
    bool have_last;
    uint32_t samples;     /* readings given to the heading filter */
    uint16_t hflags;      /* heading flags of the last update */
    int32_t cal[12];      /* the calibration in use, wire format (offset uT, matrix row-major; Q16.16) */
    int32_t cal_stage[12]; /* SET_MAGCAL parts received since the last one applied */
    uint8_t cal_parts;    /* bit k: part k is in cal_stage */
#if FW_MAG
    fw_magcal_t magcal;   /* cal in the library's form */
    fw_heading_t heading; /* the library's heading state beside the 6-axis filter */
#endif
} app_mag_t;

typedef struct {
    link_t link;
    mpu6050_t imu;
    mpu6050_config_t cfg;
    fw_ahrs_t ahrs;       /* the library's filter (FW_AHRS) */
    uint8_t sensor;       /* IMUQ_SENSOR_* */
    bool streaming;
    uint16_t frame_mask;  /* IMUQ_SEL_* */
    uint32_t sample_rate; /* Hz */
    uint16_t decim;       /* orientation every decim samples */
    uint16_t decim_count;
    uint32_t status_count;
    uint32_t samples;     /* samples given to the filter */
    uint32_t last_t_us;
    bool have_last;
    uint32_t cal_pending; /* samples of a calibration that starts with the next sample, 0 = none */
    uint32_t cal_delay;   /* samples to let pass before the pending calibration starts (gyro settling) */
    uint32_t cal_left;    /* samples left in a running calibration (the current one included), 0 = none */
    uint32_t missed;      /* data-ready events not serviced in time (overwritten samples) */
    uint32_t bad_reads;   /* consecutive failed burst reads */
    uint32_t retry_at_us; /* next bring-up attempt while the sensor is missing */
    uint32_t drdy_deadline_us; /* data-ready must arrive before this while the sensor is up */
    app_mag_t mag;
    app_cost_t cost;
} app_t;

/* Brings everything up, sends the boot HELLO and streams; returns only in benchmark builds. */
void app_run(app_t *a);

#endif
