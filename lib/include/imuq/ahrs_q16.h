/** @file
 * 6-axis attitude filter, integer path (no FPU, no division on the per-sample path), any IMU. */
#ifndef IMUQ_AHRS_Q16_H
#define IMUQ_AHRS_Q16_H

#include <stddef.h>
#include <stdint.h>
#include "imuq/types.h"
#include "imuq/sensor.h"
#include "imuq/ahrs.h"
#include "imuq/integrate_q16.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Filter state: caller-allocated, touch only through the functions (algorithm: imuq/ahrs.h; number formats in
 * ahrs_q16.c). */
typedef struct {
    imuq_ahrs_core_t core;        /**< integer bookkeeping shared with the float twin */
    /* derived constants */
    uint32_t w_acc;               /**< sqrt2 / tau_acc per us, Q40 */
    uint32_t w_rest;              /**< sqrt2 / tau_rest per us, Q40 */
    uint32_t w_mot;               /**< ... in motion now (phase_adapt: between w_acc and w_rest) */
    uint32_t k_rf;                /**< 1 / rest_filter_us per us, Q40 */
    uint32_t k_l40;               /**< 1 / tau_acc per us, Q40: the linear-acceleration level's low-pass */
    uint32_t w_l40;               /**< sqrt2 sqrt(sigma_b0 / T_m) per us, Q40: the time-constant rule's scale */
    uint32_t rest_g2;             /**< rest gyro threshold squared, (rad/s)^2 Q32 */
    uint32_t rest_a2;             /**< rest accelerometer threshold squared, g^2 Q32 */
    int32_t sb25;                 /**< bias_sigma_init (rate25): the bias unit of the Kalman */
    int32_t ss30;                 /**< scale_sigma_init (Q30): the scale unit of the Kalman */
    int32_t inv_sb;               /**< 2^40 / sb25 */
    int32_t rho20;                /**< ss / sb (s/rad), Q20: scale regressors into Kalman units */
    int32_t vb30;                 /**< bias process noise per second, normalised, Q30 */
    int32_t vs30;                 /**< scale process noise per second, normalised, Q30 */
    int32_t wm20;                 /**< measurement noise x seconds in motion, normalised, Q20 */
    int32_t wr20;                 /**< ... at rest */
    int32_t sm30;                 /**< converged variance in motion, normalised, Q30 */
    int32_t sr30;                 /**< ... at rest */
    int32_t clip20;               /**< motion innovation clip, normalised, Q20 */
    int32_t bmax25;               /**< bias estimate limit, rate25 */
    int32_t smax30;               /**< scale estimate limit, Q30 */
    /* attitude */
    imuq_integrate_q16_t gyr;          /**< q_gyr, Q30 */
    int32_t acc[4];               /**< q_acc, Q30 */
    int32_t lp_v[3];              /**< inertial low-pass of the accelerometer, g Q25: velocity state */
    int32_t lp_y[3];              /**< ... output */
    int32_t rinv;                 /**< 1 / |lp_y|, 1/g Q14 (0: |lp_y| < 1/2 g), refreshed per estimator block */
    /* rest detection */
    int32_t rg_y[3];              /**< gyro low-pass, rate25 */
    int32_t ra_y[3];              /**< accel low-pass, g Q16 */
    uint32_t ms_g;                /**< mean-square gyro deviation, Q32 */
    uint32_t ms_a;                /**< mean-square accelerometer deviation, Q32 */
    uint32_t ms_l;                /**< linear-acceleration level: mean square of the horizontal inertial-frame
                                       accelerometer's deviation from lp_y (components clamped to 1/2 g), g^2 Q32 */
    /* estimates and covariance (normalised by sb25 / ss30; block diagonal: two packed 3x3, Q30) */
    int32_t b25[3];               /**< bias estimate, rate25 */
    int32_t k30[3];               /**< scale correction estimate, Q30 */
    int32_t p[12];                /**< covariance, normalised, Q30: two packed symmetric 3x3 blocks */
    /* inclination block sums */
    int32_t ai_sum[3];            /**< R_gyr a summed, g Q20 */
    int32_t g_sum[3];             /**< gyro summed, rad/s Q19 */
    int32_t a_sum[3];             /**< accel summed, g Q16 */
    /* estimator block sums */
    int32_t gsum[9];              /**< R_gyr, Q15 */
    int32_t usum[9];              /**< R_gyr diag(rate), rad/s Q14 */
    int32_t phi[3];               /**< corrections (rotation vectors, quasi-inertial frame), rad Q30 */
    /* the latched blocks (their steps run over the next updates, imuq/ahrs.h) */
    int32_t ai_p[3];              /**< latched inclination block: R_gyr a summed, g Q20 */
    int32_t gsum_p[9];            /**< latched estimator block: R_gyr summed, Q15 */
    int32_t usum_p[9];            /**< ... R_gyr diag(rate) summed, rad/s Q14 */
    int32_t phi_p[3];             /**< ... corrections summed, rad Q30 */
    int32_t sc[6];                /**< the step in progress: a row's bias entries (Q15), or P h (Q27) */
    int64_t sc_s;                 /**< ... h P h + w (Q27; <= 0: no update), or sigma_h^2 (Q30) */
    int32_t sc_e;                 /**< ... the scaled innovation (Q20 x 2^c) */
    int16_t h_v[14];              /**< low-passes of the regressor rows (Q15 bias rows, rad/s Q10 scale rows) */
    int16_t h_y[14];              /**< low-passes of their product with the estimate (rad/s Q15) */
    int16_t accel[3];             /**< last accelerometer sample, g Q11 */
    uint16_t cal_moved;           /**< calibration: not still at some block */
    int32_t cal_sum[3];           /**< calibration: gyro summed, rad/s Q15 (saturating) */
} imuq_ahrs_q16_t;

/** Reset to identity, not initialised, zero bias. settings NULL = defaults; out-of-range settings are clamped
 * (imuq_ahrs_settings_t ranges), the caller's struct is not modified. */
void imuq_ahrs_init_q16(imuq_ahrs_q16_t *f, const imuq_ahrs_settings_t *settings);
/** One sample from any IMU at full precision: gyro as rate25 (rad/s x 2^25, sensor.h; Q16 rad/s times 512),
 * accelerometer in g (Q16.16; components clamped to +-16 g), dt_us since the previous
 * sample. Outcomes as imuq_ahrs_update_f32 (flags, dt, first sample); |rate| at or beyond the settings' gyro
 * full scale is clipped and counts as saturated; |a| < 1/16 g is not used (ACCEL_ZERO). Returns the flags. */
uint32_t imuq_ahrs_update_q16(imuq_ahrs_q16_t *f, imuq_rate25_t gyro, imuq_vec3_q16_t accel_g, uint32_t dt_us);
/** One MPU-6050-style sample: counts and the settings' ranges (conversion without loss, sensor.h); a gyro axis
 * at +-32767/-32768 is saturated, an accelerometer axis there makes the sample unusable (ACCEL_REJECTED). */
uint32_t imuq_ahrs_update_raw_q16(imuq_ahrs_q16_t *f, imuq_raw_t raw, uint32_t dt_us);

imuq_quat_q16_t imuq_ahrs_get_quat_q16(const imuq_ahrs_q16_t *f);      /**< body -> earth (ENU), Q16, rounded */
void imuq_ahrs_get_quat_q30_q16(const imuq_ahrs_q16_t *f, int32_t q30[4]); /**< the same in Q2.30 */
imuq_vec3_q16_t imuq_ahrs_get_euler_q16(const imuq_ahrs_q16_t *f);     /**< roll, pitch, yaw (rad), ZYX */
imuq_vec3_q16_t imuq_ahrs_get_gravity_q16(const imuq_ahrs_q16_t *f);   /**< unit "up" in body axes */
imuq_vec3_q16_t imuq_ahrs_get_linear_accel_q16(const imuq_ahrs_q16_t *f); /**< last accel minus gravity, body, g */
imuq_vec3_q16_t imuq_ahrs_get_bias_q16(const imuq_ahrs_q16_t *f);      /**< gyro bias estimate, rad/s */
imuq_vec3_q16_t imuq_ahrs_get_scale_q16(const imuq_ahrs_q16_t *f);     /**< gyro scale correction (x (1 + s)) */
uint32_t imuq_ahrs_get_flags_q16(const imuq_ahrs_q16_t *f);            /**< flags of the last update (0 after init) */
/** Set the bias estimate (rad/s, Q16, x 512 to rate25 saturating; clamped to the settings' limit), e.g. restored
 * from storage. */
void imuq_ahrs_set_bias_q16(imuq_ahrs_q16_t *f, imuq_vec3_q16_t bias_rads);
/** Explicit bias calibration, as imuq_ahrs_calibrate_start_f32 / _finish_f32. */
void imuq_ahrs_calibrate_start_q16(imuq_ahrs_q16_t *f);
/** As imuq_ahrs_calibrate_finish_f32: the count, or IMUQ_AHRS_CAL_* (< 0) with the bias unchanged; the mean is
 * rounded to nearest in rad/s Q15 (the sum saturates), then clamped to bias_max_mdps. */
int32_t imuq_ahrs_calibrate_finish_q16(imuq_ahrs_q16_t *f);
/** The wire outputs at once, bit for bit those of imuq_ahrs_get_quat_q16, imuq_ahrs_get_bias_q16 and
 * imuq_ahrs_get_flags_q16. */
void imuq_ahrs_get_output_q16(const imuq_ahrs_q16_t *f, imuq_ahrs_output_t *out);

size_t imuq_ahrs_state_size_q16(void); /**< sizeof(imuq_ahrs_q16_t), for bindings */
/** Batch helpers (bindings, tests): rows in[6*i..] = gyro rate25 x,y,z, accel Q16 g x,y,z; raw rows
 * raw[6*i..] = ax,ay,az,gx,gy,gz counts. out_q16[4*i..] = Q16 quaternion after sample i, out_flags[i] (either
 * may be NULL). Returns n. */
size_t imuq_ahrs_run_q16(imuq_ahrs_q16_t *f, const int32_t *in, const uint32_t *dt_us, size_t n, int32_t *out_q16,
                         uint32_t *out_flags);
/** Batch helper of imuq_ahrs_update_raw_q16 (raw rows, as above); out_q16 and out_flags may be NULL. Returns n. */
size_t imuq_ahrs_run_raw_q16(imuq_ahrs_q16_t *f, const int16_t *raw, const uint32_t *dt_us, size_t n,
                             int32_t *out_q16, uint32_t *out_flags);

#ifdef __cplusplus
}
#endif

#endif
