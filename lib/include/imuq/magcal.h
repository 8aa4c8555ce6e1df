/** @file
 * Magnetometer units and calibration, both arithmetics: counts -> uT, then hard iron (offset) and soft iron
 * (3x3 matrix): m = M (m_raw - offset). The parameters come from `imuq magcal` (an ellipsoid fit). */
#ifndef IMUQ_MAGCAL_H
#define IMUQ_MAGCAL_H

#include <stddef.h>
#include <stdint.h>
#include "imuq/types.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Calibration, integer path: offset uT Q16.16, matrix Q16.16 row-major (identity: 65536 on the diagonal). */
typedef struct {
    int32_t offset[3];  /**< hard iron, uT, Q16.16 */
    int32_t matrix[9];  /**< soft iron, row-major, Q16.16 */
} imuq_magcal_q16_t;

/** Calibration, float path: offset uT, matrix row-major. */
typedef struct {
    float offset[3];    /**< hard iron, uT */
    float matrix[9];    /**< soft iron, row-major */
} imuq_magcal_f32_t;

void imuq_magcal_identity_q16(imuq_magcal_q16_t *c); /**< offset 0, matrix identity */
void imuq_magcal_identity_f32(imuq_magcal_f32_t *c); /**< offset 0, matrix identity */
/** M (m - offset): the differences saturate to int32, each row's three products are summed exactly (64 bit) and
 * rounded to nearest (ties away from zero) once, then saturated to Q16.16. */
imuq_vec3_q16_t imuq_magcal_apply_q16(const imuq_magcal_q16_t *c, imuq_vec3_q16_t m_ut);
/** M (m - offset) in single precision (non-finite in, non-finite out: the heading module rejects it). */
imuq_vec3_f32_t imuq_magcal_apply_f32(const imuq_magcal_f32_t *c, imuq_vec3_f32_t m_ut);
/** Counts -> uT Q16.16: counts x num / den, exact product, rounded to nearest (ties away from zero), e.g.
 * QMC5883L at +-2 G: 1 / 120; at +-8 G: 1 / 30; AK8963 16 bit: 3 / 20. den 0 gives 0; saturates. */
imuq_vec3_q16_t imuq_mag_counts_to_ut_q16(const int16_t counts[3], uint32_t num, uint32_t den);
/** Counts -> uT in single precision: counts x num / den (den 0 gives 0). */
imuq_vec3_f32_t imuq_mag_counts_to_ut_f32(const int16_t counts[3], uint32_t num, uint32_t den);
/** Batch helper (bindings, the firmware's replay): counts[3*i..] -> uT Q16 (num / den), then the calibration c
 * (NULL: none), into out_ut[3*i..], each row exactly as imuq_mag_counts_to_ut_q16 + imuq_magcal_apply_q16. */
size_t imuq_magcal_run_q16(const imuq_magcal_q16_t *c, const int16_t *counts, size_t n, uint32_t num, uint32_t den,
                           int32_t *out_ut);
/** Batch helper, float path: rows as imuq_mag_counts_to_ut_f32 + imuq_magcal_apply_f32 (c NULL: none). */
size_t imuq_magcal_run_f32(const imuq_magcal_f32_t *c, const int16_t *counts, size_t n, uint32_t num, uint32_t den,
                           float *out_ut);

#ifdef __cplusplus
}
#endif

#endif
