/* 6-axis attitude filter, shared by both arithmetics: settings (integer units), flags, calibration results
 * (the file's documentation block follows). */
#ifndef IMUQ_AHRS_H
#define IMUQ_AHRS_H

#include <stddef.h>
#include <stdint.h>
#include "imuq/sensor.h"

#ifdef __cplusplus
extern "C" {
#endif

/** @file
 * The filter (ahrs_q16.h integer path, ahrs_f32.h float path; the same algorithm, phase for phase):
 * - strapdown: the gyro (bias and scale corrected) is integrated into q_gyr (exact constant-rate step);
 * - inclination: the accelerometer is rotated into the quasi-inertial frame of q_gyr and low-passed there
 *   (a 2nd-order Butterworth-like state-variable filter, time constant tau_acc_us), so that linear
 *   accelerations average out while gravity stays put; a correction q_acc (about horizontal axes only) turns
 *   that low-passed vector to earth "up" at every sample. The attitude is q_acc (x) q_gyr (body -> earth ENU);
 * - gyro bias and scale: a Kalman filter over 6 states (bias x,y,z and scale error x,y,z) fed every
 *   estimator_period_us: in motion by the inclination corrections (the earth-frame drift they undo, modelled
 *   through the same low-pass), at rest by the low-passed gyro;
 * - rest: the gyro and the accelerometer stay within rest_gyro_mdps / rest_accel_mg (RMS) of their own
 *   low-pass for rest_time_us (bias-independent: an uncalibrated gyro is still recognised at rest); at rest the
 *   inclination low-pass runs with tau_rest_us;
 * - time constant: in motion the inclination low-pass balances the two errors it trades, the bias's drift
 *   (sigma_h x tau, sigma_h the bias's horizontal uncertainty) and the linear acceleration it lets through
 *   (sigma_L x T_m / tau, sigma_L the measured RMS of the horizontal inertial-frame accelerometer's deviation from
 *   the low-pass, T_m = IMUQ_AHRS_MOTION_TIME_US): tau = sqrt(T_m sigma_L / sigma_h) within [tau_rest_us,
 *   tau_acc_us]: short while the bias is unknown and the motion smooth, long where the body accelerates, whether
 *   or not the run began at rest; the first tau_rest_us of it is a running mean (start-up).
 * No sample is ever rejected for |a| far from 1 g (an inertial average needs them all: a rejected
 * acceleration phase leaves its deceleration uncancelled); only unusable samples are skipped (zero vector,
 * non-finite, saturated accelerometer). Method and measurements: docs/FILTER.md. */

/* Flags (return of update and imuq_ahrs_get_flags_*): "sample" flags describe the last update only, the others
 * are states. The values are on the wire (ORIENTATION/STATUS flags): do not renumber. */
#define IMUQ_AHRS_FLAG_INITIALISED    0x0001u /**< state: attitude set from a usable accelerometer sample */
#define IMUQ_AHRS_FLAG_STARTUP        0x0002u /**< state: within tau_acc_us of the initialisation (converging) */
#define IMUQ_AHRS_FLAG_RECOVERING     0x0004u /**< state: after gyro saturation: fast low-pass, no learning */
#define IMUQ_AHRS_FLAG_AT_REST        0x0008u /**< state: still for rest_time_us: bias from the gyro */
#define IMUQ_AHRS_FLAG_CALIBRATING    0x0010u /**< state: explicit bias calibration collecting samples */
#define IMUQ_AHRS_FLAG_ACCEL_REJECTED 0x0020u /**< sample: accelerometer not used (zero, saturated, non-finite) */
#define IMUQ_AHRS_FLAG_ACCEL_ZERO     0x0040u /**< sample: |a| < 1/16 g (zero vector, deep free fall): not used */
#define IMUQ_AHRS_FLAG_GYRO_SATURATED 0x0080u /**< sample: a gyro axis at full scale (clipped rate integrated) */
#define IMUQ_AHRS_FLAG_DT_ZERO        0x0100u /**< sample: dt = 0, ignored (state unchanged) */
#define IMUQ_AHRS_FLAG_DT_CLAMPED     0x0200u /**< sample: dt > dt_max_us, integrated over dt_max_us only */
#define IMUQ_AHRS_FLAG_BAD_INPUT      0x0400u /**< float path: gyro non-finite, or accel non-finite or >= 1e6 g */
#define IMUQ_AHRS_FLAG_ACCEL_MOVING   0x0800u /**< sample: | |a| - 1 g | > 0.1 g (linear acceleration; used) */
#define IMUQ_AHRS_FLAG_BIAS_LIMIT     0x1000u /**< state: a bias component at +-bias_max_mdps: the gyro's bias is
                                                   beyond what the filter corrects (the attitude is not trusted) */

/** The time-constant rule's motion time scale: the correlation time of a moving body's velocity (1 s; a hand, a
 * vehicle, a drone holding station): linear acceleration leaks through the inclination low-pass as about
 * sigma_L x (this / tau), the bias as sigma_h x tau, and tau = sqrt(this x sigma_L / sigma_h) balances them. */
#define IMUQ_AHRS_MOTION_TIME_US 1000000u

/* Calibration results (imuq_ahrs_calibrate_finish_*): > 0 is the number of samples averaged. */
#define IMUQ_AHRS_CAL_NOT_STARTED (-1) /**< finish without a start (or a second finish): bias unchanged */
#define IMUQ_AHRS_CAL_TOO_FEW     (-2) /**< fewer than IMUQ_AHRS_CAL_MIN_SAMPLES samples */
#define IMUQ_AHRS_CAL_MOVED       (-3) /**< not still throughout (see calibrate_finish): bias unchanged */
#define IMUQ_AHRS_CAL_MIN_SAMPLES 16 /**< fewest samples a calibration averages */
#define IMUQ_AHRS_CAL_MAX_SAMPLES 65535 /**< later samples are not accumulated */

/** Settings, in integer physical units, shared by both arithmetics (the same values give the same filter).
 * imuq_ahrs_settings_default() / IMUQ_AHRS_SETTINGS_DEFAULT give the documented defaults; out-of-range values
 * are clamped by init to the range given (so every accepted setting is free of overflow). */
typedef struct {
    imuq_gyro_range_t gyro_range;    /**< raw path: counts -> rad/s; SI path: |rate| >= this full scale counts as
                                          saturated (default 2000 dps) */
    imuq_accel_range_t accel_range;  /**< raw path: counts -> g (default 16 g) */
    uint32_t tau_acc_us;             /**< inclination low-pass time constant, moving, bias known [100 ms, 60 s] (3 s) */
    uint32_t tau_rest_us;            /**< ... at rest and in recovery [10 ms, tau_acc_us] (0.5 s) */
    uint32_t bias_sigma_init_mdps;   /**< initial bias uncertainty, mdeg/s [100, 10 000] (500) */
    uint32_t bias_sigma_motion_mdps; /**< converged bias uncertainty in motion [10, 10 000] (100) */
    uint32_t bias_sigma_rest_mdps;   /**< converged bias uncertainty at rest [1, 10 000] (30) */
    uint32_t bias_walk_mdps;         /**< bias uncertainty added per 100 s without information [1, 10 000] (100) */
    uint32_t bias_max_mdps;          /**< bias estimate limited to +-this [100, 50 000] (30 000 = 30 deg/s: beyond
                                          the MPU-6050's +-20 deg/s zero-rate tolerance); an estimate held at the
                                          limit sets IMUQ_AHRS_FLAG_BIAS_LIMIT */
    uint32_t motion_clip_mdps;       /**< motion innovations clipped to +-this [10, 100 000] (2 000) */
    uint32_t scale_sigma_init_ppm;   /**< initial gyro scale uncertainty [0, 50 000] (20 000 = 2 %); 0: scale
                                          estimation off */
    uint32_t scale_walk_ppm;         /**< scale uncertainty added per 100 s [0, 100 000] (1 000) */
    uint32_t scale_max_ppm;          /**< scale correction limited to +-this [0, 100 000] (50 000) */
    uint32_t rest_gyro_mdps;         /**< rest: RMS gyro deviation from its low-pass below this [1, 100 000] (2 000) */
    uint32_t rest_accel_mg;          /**< rest: RMS accel deviation from its low-pass below this [1, 1 000] (51) */
    uint32_t rest_time_us;           /**< rest: for this long [0, 60 s] (1 s); 0 disables rest detection */
    uint32_t rest_filter_us;         /**< rest: time constant of those low-passes [10 ms, 10 s] (0.5 s) */
    uint32_t recovery_us;            /**< after gyro saturation: fast low-pass, no learning [0, 60 s] (1 s) */
    uint32_t inclination_period_us;  /**< the accelerometer samples of this long are averaged into one low-pass
                                          and correction step, and rest is decided that often [1 ms, 100 ms]
                                          (20 ms; at most 64 samples) */
    uint32_t estimator_period_us;    /**< bias/scale update period [inclination_period_us, 1 s] (100 ms; at most
                                          2048 samples) */
    uint32_t dt_max_us;              /**< longer dt is clamped to this [1, 1 s] (100 ms) */
} imuq_ahrs_settings_t;

/** Integer bookkeeping of a filter, part of both states (touch only through the filter functions). */
typedef struct {
    uint32_t dt_max_us;      /**< settings' dt_max_us */
    uint32_t rest_time_us;   /**< settings' rest_time_us */
    uint32_t recovery_us;    /**< settings' recovery_us */
    uint32_t sub_us;         /**< settings' inclination_period_us */
    uint32_t est_us;         /**< settings' estimator_period_us */
    uint32_t flags;          /**< flags of the last update (the state flags persist) */
    uint32_t rest_time;      /**< us still in a row (saturates) */
    uint32_t startup_left;   /**< us left of the start-up period */
    uint32_t recovery_left;  /**< us left of the recovery period */
    uint32_t sub_time;       /**< us in the inclination block */
    uint32_t est_time;       /**< us in the estimator block */
    uint16_t sub_flags;      /**< sample flags seen in the inclination block (saturation) */
    uint16_t est_n;          /**< samples in the estimator block */
    uint16_t cal_n;          /**< samples in the running calibration */
    uint8_t sub_n;           /**< samples in the inclination block */
    uint8_t sub_na;          /**< ... of them with a usable accelerometer */
    uint8_t gyro_range;      /**< settings' gyro_range */
    uint8_t accel_range;     /**< settings' accel_range */
    uint8_t rest_seed;       /**< 1: the next inclination block re-seeds the rest low-passes (calibrate_start) */
    uint16_t avg_n;          /**< start-up: inclination blocks averaged so far */
    uint16_t avg_blocks;     /**< start-up: inclination blocks to average (tau_rest_us) */
    uint16_t lin_n;          /**< inclination blocks in the linear-acceleration level so far (saturates) */
    /* the deferred block work (one step per update, the block sums latched): */
    uint8_t incl_pend;       /**< the latched inclination block's step due: 1 its low-pass, 2 its turn (0: none) */
    uint8_t incl_last;       /**< 1: that block ended an estimator block (its turn belongs to the latched one) */
    uint8_t est_stage;       /**< the latched estimator block's next step (0: none due) */
    uint8_t pend_na;         /**< latched inclination block: samples with a usable accelerometer */
    uint16_t pend_fl;        /**< ... its flags (low 16 bits) */
    uint16_t pend_est_fl;    /**< latched estimator block: its flags (low 16 bits) */
    uint32_t pend_sub_time;  /**< latched inclination block: us */
    uint32_t pend_est_time;  /**< latched estimator block: us */
    uint16_t pend_est_n;     /**< ... samples */
} imuq_ahrs_core_t;

/** The defaults, as a constant initialiser. */
#define IMUQ_AHRS_SETTINGS_DEFAULT {IMUQ_GYRO_2000DPS, IMUQ_ACCEL_16G, 3000000u, 500000u, 500u, 100u, 30u, 100u, \
                                    30000u, 2000u, 20000u, 1000u, 50000u, 2000u, 51u, 1000000u, 500000u, 1000000u, \
                                    20000u, 100000u, 100000u}
/** The defaults, as an object. */
extern const imuq_ahrs_settings_t imuq_ahrs_settings_default_value;
/** Fill *s with the defaults (s must not be NULL). */
void imuq_ahrs_settings_default(imuq_ahrs_settings_t *s);
/** sizeof(imuq_ahrs_settings_t), for bindings that mirror the struct. */
size_t imuq_ahrs_settings_size(void);

/** What a device sends of either twin, in the wire's formats (imuq/frame.h: ORIENTATION q and flags, STATUS
 * gyro_bias and filter_flags): filled by imuq_ahrs_get_output_q16 / imuq_ahrs_get_output_f32. */
typedef struct {
    imuq_quat_q16_t q;    /**< body -> earth (ENU), Q16.16 */
    imuq_vec3_q16_t bias; /**< gyro bias estimate, rad/s, Q16.16 */
    uint32_t flags;       /**< flags of the last update (IMUQ_AHRS_FLAG_*: what it returned, as get_flags) */
} imuq_ahrs_output_t;

#ifdef __cplusplus
}
#endif

#endif
