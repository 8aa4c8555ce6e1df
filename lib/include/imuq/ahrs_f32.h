/** @file
 * 6-axis attitude filter, float path: the algorithm of ahrs_q16.h in single-precision float, any IMU. */
#ifndef IMUQ_AHRS_F32_H
#define IMUQ_AHRS_F32_H

#include <stddef.h>
#include <stdint.h>
#include "imuq/types.h"
#include "imuq/sensor.h"
#include "imuq/ahrs.h"
#include "imuq/integrate_f32.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Filter state: caller-allocated, touch only through the functions (algorithm: imuq/ahrs.h). */
typedef struct {
    imuq_ahrs_core_t core;        /**< integer bookkeeping shared with the Q16 twin */
    /* derived constants */
    float gyro_fs;                /**< rad/s: SI saturation threshold */
    float gyro_k;                 /**< rad/s per gyro count (imuq_gyro_to_rads_f32's factor) */
    float accel_k;                /**< g per accelerometer count (1 / LSB per g) */
    float w_acc;                  /**< inclination low-pass natural frequency sqrt2 / tau_acc, rad/s */
    float w_rest;                 /**< ... sqrt2 / tau_rest, rad/s */
    float w_mot;                  /**< ... in motion now (phase_adapt: between w_acc and w_rest) */
    float k_rf;                   /**< rest detection low-pass: 1 / time constant, per us */
    float k_l;                    /**< linear-acceleration level low-pass: 1 / tau_acc, per us */
    float w_l;                    /**< sqrt2 sqrt(sigma_b0 / T_m), per second: the time-constant rule's scale */
    float rest_g2;                /**< rest gyro threshold squared, (rad/s)^2 */
    float rest_a2;                /**< rest accelerometer threshold squared, g^2 */
    float sb0;                    /**< initial bias sigma, rad/s */
    float pb0;                    /**< initial bias variance (the cap) */
    float ps0;                    /**< initial scale variance (the cap) */
    float vb;                     /**< bias process noise per second, (rad/s)^2 */
    float vs;                     /**< scale process noise per second */
    float wm;                     /**< measurement noise W = w / T + sigma^2: w in motion */
    float wr;                     /**< ... w at rest */
    float sm2;                    /**< ... sigma^2 in motion */
    float sr2;                    /**< ... sigma^2 at rest */
    float clip;                   /**< motion innovation clip, rad/s */
    float bmax;                   /**< bias estimate limit, rad/s */
    float smax;                   /**< scale estimate limit */
    /* attitude */
    imuq_integrate_f32_t gyr;          /**< q_gyr: strapdown, body -> quasi-inertial */
    imuq_quat_f32_t acc;               /**< q_acc: inclination correction, quasi-inertial -> earth */
    float lp_v[3];                /**< inertial low-pass of the accelerometer (g), velocity state */
    float lp_y[3];                /**< ... output */
    float lp_c[3];                /**< ... Kahan compensation of lp_y */
    float rinv;                   /**< 1 / |lp_y|, refreshed per estimator block (0: unknown) */
    /* rest detection */
    float rg_y[3];                /**< gyro low-pass, rad/s */
    float ra_y[3];                /**< accelerometer low-pass, g */
    float ms_g;                   /**< mean-square gyro deviation from rg_y */
    float ms_a;                   /**< mean-square accelerometer deviation from ra_y */
    float ms_l;                   /**< linear-acceleration level: mean square of the horizontal inertial-frame
                                       accelerometer's deviation from lp_y (components clamped to 1/2 g), g^2 */
    /* bias (rad/s) and scale correction; covariance (block diagonal: two packed 3x3) */
    float x[6];                   /**< estimate: bias x, y, z (rad/s), scale correction x, y, z */
    float p[12];                  /**< covariance: two packed symmetric 3x3 blocks */
    /* inclination block sums */
    float ai_sum[3];              /**< R_gyr a summed (quasi-inertial accelerometer) */
    float g_sum[3];               /**< gyro summed */
    float a_sum[3];               /**< accelerometer summed */
    /* estimator block sums: R_gyr, R_gyr diag(rate), corrections (quasi-inertial rotation vectors) */
    float gsum[9];                /**< R_gyr summed */
    float usum[9];                /**< R_gyr diag(rate) summed */
    float phi[3];                 /**< corrections summed (quasi-inertial rotation vectors) */
    /* the latched blocks (their steps run over the next updates, imuq/ahrs.h) */
    float ai_p[3];                /**< latched inclination block: R_gyr a summed */
    float gsum_p[9];              /**< latched estimator block: R_gyr summed */
    float usum_p[9];              /**< ... R_gyr diag(rate) summed */
    float phi_p[3];               /**< ... corrections summed */
    float sc[6];                  /**< the step in progress: a row's bias entries, or P h */
    float sc_e;                   /**< ... the innovation */
    float sc_s;                   /**< ... h P h + w (<= 0: no update), or sigma_h^2 */
    float h_v[14];                /**< low-passes of the regressor rows */
    float h_y[14];                /**< low-passes of their product with the estimate */
    float accel_g[3];             /**< last accelerometer sample, g */
    float cal_sum[3];             /**< calibration: gyro summed (rad/s) */
    uint32_t cal_moved;           /**< calibration: not still at some block */
} imuq_ahrs_f32_t;

/** Reset to identity, not initialised, zero bias. settings NULL = defaults; out-of-range settings are clamped
 * (imuq_ahrs_settings_t ranges), the caller's struct is not modified. */
void imuq_ahrs_init_f32(imuq_ahrs_f32_t *f, const imuq_ahrs_settings_t *settings);
/** One sample from any IMU: gyro rad/s, accelerometer in g (specific force: +1 g up at rest), dt_us since the
 * previous sample (the rate holds over that interval). Returns the flags (imuq/ahrs.h).
 * - The first usable accelerometer sample sets the attitude (gravity up, heading 0); its dt is not integrated.
 * - dt_us = 0: ignored (DT_ZERO) once initialised; dt_us > dt_max_us: clamped (DT_CLAMPED).
 * - Non-finite gyro component: the sample is ignored (BAD_INPUT, state unchanged apart from the flags).
 * - Non-finite accel component, |a| < 1/16 g or an axis beyond 1e6 g: accel unused (ACCEL_REJECTED); the gyro
 *   is integrated.
 * - |rate| at or beyond the settings' gyro full scale: clipped, saturated (recovery period, no learning). */
uint32_t imuq_ahrs_update_f32(imuq_ahrs_f32_t *f, imuq_vec3_f32_t gyro_rads, imuq_vec3_f32_t accel_g, uint32_t dt_us);
/** One MPU-6050-style sample: counts and the settings' ranges; a gyro axis at +-32767/-32768 is saturated, an
 * accelerometer axis there makes the sample unusable (ACCEL_REJECTED). */
uint32_t imuq_ahrs_update_raw_f32(imuq_ahrs_f32_t *f, imuq_raw_t raw, uint32_t dt_us);

imuq_quat_f32_t imuq_ahrs_get_quat_f32(const imuq_ahrs_f32_t *f);       /**< body -> earth (ENU), unit */
imuq_vec3_f32_t imuq_ahrs_get_euler_f32(const imuq_ahrs_f32_t *f);      /**< roll, pitch, yaw (rad), ZYX */
imuq_vec3_f32_t imuq_ahrs_get_gravity_f32(const imuq_ahrs_f32_t *f);    /**< unit "up" in body axes */
imuq_vec3_f32_t imuq_ahrs_get_linear_accel_f32(const imuq_ahrs_f32_t *f); /**< last accel minus gravity, body, g */
imuq_vec3_f32_t imuq_ahrs_get_bias_f32(const imuq_ahrs_f32_t *f);       /**< gyro bias estimate, rad/s */
imuq_vec3_f32_t imuq_ahrs_get_scale_f32(const imuq_ahrs_f32_t *f);      /**< gyro scale correction (rate x (1 + s)) */
uint32_t imuq_ahrs_get_flags_f32(const imuq_ahrs_f32_t *f);             /**< flags of the last update (0 after init) */
/** Set the bias estimate (rad/s, clamped to the settings' limit; non-finite ignored), e.g. from storage. */
void imuq_ahrs_set_bias_f32(imuq_ahrs_f32_t *f, imuq_vec3_f32_t bias_rads);

/** Explicit bias calibration (hold still): start clears the accumulators; every update adds its gyro sample;
 * finish sets the bias to their mean and returns the count, or IMUQ_AHRS_CAL_* (< 0) leaving the bias unchanged:
 * too few samples, or moved (an inclination block of the window was no rest candidate: the rest test's RMS gyro
 * or accelerometer deviation above rest_gyro_mdps / rest_accel_mg). The filter keeps running meanwhile. */
void imuq_ahrs_calibrate_start_f32(imuq_ahrs_f32_t *f);
/** Ends the calibration: the sample count (IMUQ_AHRS_CAL_MIN_SAMPLES..IMUQ_AHRS_CAL_MAX_SAMPLES; bias = the mean,
 * clamped to bias_max_mdps, its variance reset to the rest value), or IMUQ_AHRS_CAL_NOT_STARTED / _TOO_FEW / _MOVED
 * with the bias unchanged. CALIBRATING is cleared in every case. */
int32_t imuq_ahrs_calibrate_finish_f32(imuq_ahrs_f32_t *f);
/** The wire outputs in Q16.16: every component of imuq_ahrs_get_quat_f32 and imuq_ahrs_get_bias_f32 times 2^16,
 * rounded to nearest (ties away from zero) from the exact float value, saturating at IMUQ_Q16_MIN / IMUQ_Q16_MAX
 * (NaN -> 0), as imuq_f32_to_q16; flags as imuq_ahrs_get_flags_f32. */
void imuq_ahrs_get_output_f32(const imuq_ahrs_f32_t *f, imuq_ahrs_output_t *out);

size_t imuq_ahrs_state_size_f32(void); /**< sizeof(imuq_ahrs_f32_t), for bindings */
/** Batch helpers (bindings, tests). SI rows si[6*i..] = gx,gy,gz (rad/s), ax,ay,az (g); raw rows
 * raw[6*i..] = ax,ay,az,gx,gy,gz counts. out[4*i..] = quaternion after sample i and out_flags[i] (either may be
 * NULL). Returns n. */
size_t imuq_ahrs_run_f32(imuq_ahrs_f32_t *f, const float *si, const uint32_t *dt_us, size_t n, float *out,
                         uint32_t *out_flags);
/** Batch helper of imuq_ahrs_update_raw_f32 (raw rows, as above); out and out_flags may be NULL. Returns n. */
size_t imuq_ahrs_run_raw_f32(imuq_ahrs_f32_t *f, const int16_t *raw, const uint32_t *dt_us, size_t n, float *out,
                             uint32_t *out_flags);

#ifdef __cplusplus
}
#endif

#endif
