/** @file
 * Quaternion algebra and rotations in Q16.16 (integer only; runs on Cortex-M0 without FPU or soft-float).
 *
 * Contract: products and sums are formed exactly in 64-bit intermediates and rounded once to Q16 (nearest, ties
 * away from zero), saturating at IMUQ_Q16_MAX/IMUQ_Q16_MIN: for inputs with components below 16384 in magnitude
 * every result component of add/sub/neg/scale/mul/conj/dot/norm/to_matrix is the correctly rounded exact value,
 * and of rotate for components below 4.0 (beyond: saturating Q16 steps, each rounded); normalize, inverse and div
 * are within 1 LSB. Larger inputs never wrap: intermediates are pre-scaled, results saturate.
 * Angles in rad; Euler ZYX: q = Rz(e.z yaw) * Ry(e.y pitch) * Rx(e.x roll). */
#ifndef IMUQ_QUAT_Q16_H
#define IMUQ_QUAT_Q16_H

#include "imuq/types.h"

#ifdef __cplusplus
extern "C" {
#endif

imuq_quat_q16_t imuq_quat_identity_q16(void); /**< (1, 0, 0, 0) = (65536, 0, 0, 0) */
imuq_quat_q16_t imuq_quat_add_q16(imuq_quat_q16_t a, imuq_quat_q16_t b); /**< a + b per component (imuq_add_q16) */
imuq_quat_q16_t imuq_quat_sub_q16(imuq_quat_q16_t a, imuq_quat_q16_t b); /**< a - b per component (imuq_sub_q16) */
imuq_quat_q16_t imuq_quat_neg_q16(imuq_quat_q16_t q); /**< -q per component (imuq_neg_q16: MIN -> MAX) */
imuq_quat_q16_t imuq_quat_scale_q16(imuq_quat_q16_t q, imuq_q16_t s); /**< s q per component (imuq_mul_q16) */
imuq_quat_q16_t imuq_quat_mul_q16(imuq_quat_q16_t a, imuq_quat_q16_t b); /**< Hamilton product a*b */
imuq_quat_q16_t imuq_quat_conj_q16(imuq_quat_q16_t q); /**< conjugate (w, -x, -y, -z); -MIN saturates to MAX */
imuq_q16_t imuq_quat_dot_q16(imuq_quat_q16_t a, imuq_quat_q16_t b); /**< 4-D dot product, one rounding */
imuq_q16_t imuq_quat_norm_q16(imuq_quat_q16_t q); /**< length |q|, correctly rounded below 16384, saturating */
/** q/|q|, length within 2^-15 of 1. Zero quaternion -> identity. */
imuq_quat_q16_t imuq_quat_normalize_q16(imuq_quat_q16_t q);
/** conj(q)/|q|^2. Zero quaternion -> zero quaternion (no division trap); results saturate for tiny |q|. */
imuq_quat_q16_t imuq_quat_inverse_q16(imuq_quat_q16_t q);
/** a * b^-1. b zero -> zero quaternion. */
imuq_quat_q16_t imuq_quat_div_q16(imuq_quat_q16_t a, imuq_quat_q16_t b);
/** v' = q v q* (for non-unit q the result is scaled by |q|^2); correctly rounded for components below 4.0. */
imuq_vec3_q16_t imuq_quat_rotate_q16(imuq_quat_q16_t q, imuq_vec3_q16_t v);
/** Rotation by angle (rad, any value) about a unit axis (used as given: not normalised), from the Q30 sin/cos of
 * the half angle, rounded to Q16 once, saturating. */
imuq_quat_q16_t imuq_quat_from_axis_angle_q16(imuq_vec3_q16_t axis, imuq_q16_t angle);
/** ZYX Euler (x roll, y pitch, z yaw) of q (any non-zero scale); at gimbal lock (cos pitch < 2^-12) roll is 0 and yaw
 * carries the combined angle. Never NaN-like: every input gives angles in [-pi, pi]; zero q -> (0, 0, 0). */
imuq_vec3_q16_t imuq_quat_to_euler_q16(imuq_quat_q16_t q);
/** Unit quaternion of ZYX Euler angles e (x roll, y pitch, z yaw; rad, any value); Q30 sin/cos, rounded once. */
imuq_quat_q16_t imuq_quat_from_euler_q16(imuq_vec3_q16_t e);
/** Row-major matrix of imuq_quat_rotate_q16: m[3*i+j] (scaled by |q|^2 for non-unit q). */
imuq_mat3_q16_t imuq_quat_to_matrix_q16(imuq_quat_q16_t q);
/** Spherical interpolation of unit quaternions along the shorter arc, t in [0, 1] (clamped); below 2^-10 rad
 * apart: normalised linear interpolation. Inputs with a component >= 16384 are normalised first, others used as
 * given. */
imuq_quat_q16_t imuq_quat_slerp_q16(imuq_quat_q16_t a, imuq_quat_q16_t b, imuq_q16_t t);

/** Per component imuq_f32_to_q16 (nearest, ties away from zero; NaN -> 0, saturating). */
imuq_quat_q16_t imuq_quat_f32_to_q16(imuq_quat_f32_t q);
/** Per component imuq_q16_to_f32 (correctly rounded). */
imuq_quat_f32_t imuq_quat_q16_to_f32(imuq_quat_q16_t q);
/** Per component imuq_f32_to_q16 (nearest, ties away from zero; NaN -> 0, saturating). */
imuq_vec3_q16_t imuq_vec3_f32_to_q16(imuq_vec3_f32_t v);
/** Per component imuq_q16_to_f32 (correctly rounded). */
imuq_vec3_f32_t imuq_vec3_q16_to_f32(imuq_vec3_q16_t v);

#ifdef __cplusplus
}
#endif

#endif
