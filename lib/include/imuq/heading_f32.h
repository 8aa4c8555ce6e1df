/** @file
 * Heading from a magnetometer beside the 6-axis filter (f32 twin; method and settings: imuq/heading.h). */
#ifndef IMUQ_HEADING_F32_H
#define IMUQ_HEADING_F32_H

#include <stddef.h>
#include <stdint.h>
#include "imuq/types.h"
#include "imuq/heading.h"
#include "imuq/ahrs_f32.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Heading state: caller-allocated beside the 6-axis state, touch only through the functions. */
typedef struct {
    imuq_heading_core_t core; /**< integer bookkeeping shared with the Q16 twin */
    float r_mag;              /**< 1 / tau_mag_us: the heading gain per us */
    float r_cur;              /**< 1 / current_tau_us (0: no low-pass) */
    float r_ref;              /**< 1 / ref_tau_us */
    float delta;              /**< heading offset, rad (the angle of cs, kept beside it) */
    float turn;               /**< "turning" threshold, rad/s */
    float cs[2];              /**< cos, sin of delta / 2 */
    float nd[2];              /**< low-passed norm (uT) and dip (rad) of the field */
    float ref[2];             /**< reference norm and dip (0 0: none) */
    float cand[2];            /**< candidate norm and dip */
    float bv[3];              /**< the gyro bias the heading has seen, body axes, rad/s */
} imuq_heading_f32_t;

/** Reset: no heading (offset 0, no reference field). settings NULL = defaults; out-of-range values are clamped. */
void imuq_heading_init_f32(imuq_heading_f32_t *h, const imuq_heading_settings_t *settings);
/** One magnetometer sample (uT, body axes, calibrated: imuq/magcal.h), dt_us since the previous magnetometer
 * sample (0 on the first), after the 6-axis update f of the same instant. Returns the heading flags. */
uint32_t imuq_heading_update_f32(imuq_heading_f32_t *h, const imuq_ahrs_f32_t *f, imuq_vec3_f32_t mag_ut, uint32_t dt_us);
/** The 9-axis attitude, body -> earth (ENU): the 6-axis f turned about "up" by the heading offset. */
imuq_quat_f32_t imuq_heading_get_quat_f32(const imuq_heading_f32_t *h, const imuq_ahrs_f32_t *f);
/** The heading offset added to the 6-axis filter's heading, rad, in (-pi, pi]. */
float imuq_heading_get_offset_f32(const imuq_heading_f32_t *h);
/** The reference field: x norm (uT), y dip (rad, positive down), z 0; all 0 before a field is accepted. */
imuq_vec3_f32_t imuq_heading_get_field_f32(const imuq_heading_f32_t *h);
/** Flags of the last update (0 after init). */
uint32_t imuq_heading_get_flags_f32(const imuq_heading_f32_t *h);
size_t imuq_heading_state_size_f32(void); /**< sizeof(imuq_heading_f32_t), for bindings */
/** Batch helper (bindings, tests): rows in[6*i..] gyro rad/s, accel g as imuq_ahrs_run_f32, mag[3*i..] uT
 * used where mag_ok[i] != 0 (NULL: every row), the magnetometer's dt the sum of dt_us since its previous row;
 * out_q[4*i..] the 9-axis quaternion, out_flags / out_hflags as imuq_heading_run_q16 (each may be NULL). */
size_t imuq_heading_run_f32(imuq_ahrs_f32_t *f, imuq_heading_f32_t *h, const float *in, const uint32_t *dt_us,
                            const float *mag, const uint8_t *mag_ok, size_t n, float *out_q, uint32_t *out_flags,
                            uint32_t *out_hflags);
/** Batch helper with raw 6-axis rows (imuq_ahrs_run_raw_f32), otherwise as imuq_heading_run_f32. */
size_t imuq_heading_run_raw_f32(imuq_ahrs_f32_t *f, imuq_heading_f32_t *h, const int16_t *raw,
                                const uint32_t *dt_us, const float *mag, const uint8_t *mag_ok, size_t n, float *out_q,
                                uint32_t *out_flags, uint32_t *out_hflags);

#ifdef __cplusplus
}
#endif

#endif
