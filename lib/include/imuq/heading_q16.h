/** @file
 * Heading from a magnetometer beside the 6-axis filter (q16 twin; method and settings: imuq/heading.h). */
#ifndef IMUQ_HEADING_Q16_H
#define IMUQ_HEADING_Q16_H

#include <stddef.h>
#include <stdint.h>
#include "imuq/types.h"
#include "imuq/heading.h"
#include "imuq/ahrs_q16.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Heading state: caller-allocated beside the 6-axis state, touch only through the functions (number formats in
 * heading_q16.c). */
typedef struct {
    imuq_heading_core_t core; /**< integer bookkeeping shared with the float twin */
    uint32_t r_cur;           /**< 2^40 / current_tau_us (0: no low-pass) */
    uint16_t r_mag;           /**< 2^32 / tau_mag_us: the heading gain per us */
    uint16_t r_ref;           /**< 2^32 / ref_tau_us */
    int32_t turn25;           /**< "turning" threshold, rate25 */
    int32_t cs[2];            /**< cos, sin of delta / 2, Q30 (delta: the heading offset) */
    int32_t bv[3];            /**< the gyro bias the heading has seen, body axes, rad/s Q35 (each within
                                   +-IMUQ_HEADING_BIAS_MAX_MRADPS) */
    int32_t nd[2];            /**< low-passed norm (uT Q16) and dip (rad Q16) of the field */
    int32_t ref[2];           /**< reference norm and dip (0 0: none) */
    int32_t cand[2];          /**< candidate norm and dip */
} imuq_heading_q16_t;

/** Reset: no heading (offset 0, no reference field). settings NULL = defaults; out-of-range values are clamped. */
void imuq_heading_init_q16(imuq_heading_q16_t *h, const imuq_heading_settings_t *settings);
/** One magnetometer sample (uT, Q16.16, body axes, calibrated: imuq/magcal.h), dt_us since the previous magnetometer
 * sample (0 on the first), after the 6-axis update f of the same instant. Returns the heading flags. */
uint32_t imuq_heading_update_q16(imuq_heading_q16_t *h, const imuq_ahrs_q16_t *f, imuq_vec3_q16_t mag_ut, uint32_t dt_us);
/** The 9-axis attitude, body -> earth (ENU), Q16 rounded: the 6-axis f turned about "up" by the heading offset. */
imuq_quat_q16_t imuq_heading_get_quat_q16(const imuq_heading_q16_t *h, const imuq_ahrs_q16_t *f);
/** The same in Q2.30 (the product of the 6-axis Q2.30 attitude and the offset, each component rounded once). */
void imuq_heading_get_quat_q30_q16(const imuq_heading_q16_t *h, const imuq_ahrs_q16_t *f, int32_t q30[4]);
/** The heading offset added to the 6-axis filter's heading, rad, in (-pi, pi]. */
int32_t imuq_heading_get_offset_q16(const imuq_heading_q16_t *h);
/** The reference field: x norm (uT), y dip (rad, positive down), z 0; all 0 before a field is accepted. */
imuq_vec3_q16_t imuq_heading_get_field_q16(const imuq_heading_q16_t *h);
/** Flags of the last update (0 after init). */
uint32_t imuq_heading_get_flags_q16(const imuq_heading_q16_t *h);
size_t imuq_heading_state_size_q16(void); /**< sizeof(imuq_heading_q16_t), for bindings */
/** Batch helper (bindings, tests): 6-axis rows in[6*i..] as imuq_ahrs_run_q16, mag[3*i..] uT Q16 used where
 * mag_ok[i] != 0 (mag_ok NULL: every row), the magnetometer's dt the sum of dt_us since its previous row.
 * out_q16[4*i..] the 9-axis quaternion after row i, out_flags[i] the 6-axis flags, out_hflags[i] the heading
 * flags (each output may be NULL). Returns n. */
size_t imuq_heading_run_q16(imuq_ahrs_q16_t *f, imuq_heading_q16_t *h, const int32_t *in, const uint32_t *dt_us,
                            const int32_t *mag, const uint8_t *mag_ok, size_t n, int32_t *out_q16,
                            uint32_t *out_flags, uint32_t *out_hflags);
/** Batch helper with raw 6-axis rows (imuq_ahrs_run_raw_q16), otherwise as imuq_heading_run_q16. */
size_t imuq_heading_run_raw_q16(imuq_ahrs_q16_t *f, imuq_heading_q16_t *h, const int16_t *raw,
                                const uint32_t *dt_us, const int32_t *mag, const uint8_t *mag_ok, size_t n,
                                int32_t *out_q16, uint32_t *out_flags, uint32_t *out_hflags);

#ifdef __cplusplus
}
#endif

#endif
