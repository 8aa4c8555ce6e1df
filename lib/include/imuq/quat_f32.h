/** @file
 * Quaternion algebra and rotations in single-precision float (the float twin of quat_q16.h; uses libm).
 *
 * Contract: IEEE float arithmetic, within 1e-6 (relative to the inputs' lengths) of a float64 reference.
 * NaN inputs propagate as NaN (no trap); zero quaternion: normalize -> identity, inverse/div -> zero.
 * Angles in rad; Euler ZYX: q = Rz(e.z yaw) * Ry(e.y pitch) * Rx(e.x roll). */
#ifndef IMUQ_QUAT_F32_H
#define IMUQ_QUAT_F32_H

#include "imuq/types.h"

#ifdef __cplusplus
extern "C" {
#endif

imuq_quat_f32_t imuq_quat_identity_f32(void); /**< (1, 0, 0, 0) */
imuq_quat_f32_t imuq_quat_add_f32(imuq_quat_f32_t a, imuq_quat_f32_t b); /**< a + b per component */
imuq_quat_f32_t imuq_quat_sub_f32(imuq_quat_f32_t a, imuq_quat_f32_t b); /**< a - b per component */
imuq_quat_f32_t imuq_quat_neg_f32(imuq_quat_f32_t q);                    /**< -q (the same rotation) */
imuq_quat_f32_t imuq_quat_scale_f32(imuq_quat_f32_t q, float s);         /**< s q per component */
/** Hamilton product a*b (as rotations: b, then a). */
imuq_quat_f32_t imuq_quat_mul_f32(imuq_quat_f32_t a, imuq_quat_f32_t b);
imuq_quat_f32_t imuq_quat_conj_f32(imuq_quat_f32_t q);                   /**< conjugate (w, -x, -y, -z) */
float imuq_quat_dot_f32(imuq_quat_f32_t a, imuq_quat_f32_t b);           /**< 4-D dot product */
float imuq_quat_norm_f32(imuq_quat_f32_t q); /**< length |q| = sqrtf(dot(q, q)) (overflows to Inf beyond ~1.8e19) */
/** q/|q|. Zero -> identity; tiny or huge components are rescaled first (no underflow/overflow); a NaN or Inf
 * component -> all four NaN. */
imuq_quat_f32_t imuq_quat_normalize_f32(imuq_quat_f32_t q);
/** conj(q)/|q|^2. Zero quaternion -> zero quaternion (no division by zero). */
imuq_quat_f32_t imuq_quat_inverse_f32(imuq_quat_f32_t q);
/** a * b^-1 = a conj(b) / |b|^2. b zero -> zero quaternion. */
imuq_quat_f32_t imuq_quat_div_f32(imuq_quat_f32_t a, imuq_quat_f32_t b);
/** v' = q v q* (for non-unit q the result is scaled by |q|^2). */
imuq_vec3_f32_t imuq_quat_rotate_f32(imuq_quat_f32_t q, imuq_vec3_f32_t v);
/** Rotation by angle (rad) about a unit axis: (cos(angle/2), sin(angle/2) axis); the axis is not normalised. */
imuq_quat_f32_t imuq_quat_from_axis_angle_f32(imuq_vec3_f32_t axis, float angle);
/** ZYX Euler (x roll, y pitch, z yaw), rad, in [-pi, pi] (pitch in [-pi/2, pi/2]); any non-zero scale of q gives
 * the same angles. At gimbal lock (cos pitch < 2^-12) roll is 0 and yaw carries the combined angle; zero q -> 0. */
imuq_vec3_f32_t imuq_quat_to_euler_f32(imuq_quat_f32_t q);
/** Unit quaternion of ZYX Euler angles e (x roll, y pitch, z yaw; rad, any range). */
imuq_quat_f32_t imuq_quat_from_euler_f32(imuq_vec3_f32_t e);
/** Row-major matrix of imuq_quat_rotate_f32: m[3*i+j] (scaled by |q|^2 for non-unit q). */
imuq_mat3_f32_t imuq_quat_to_matrix_f32(imuq_quat_f32_t q);
/** Spherical interpolation of unit quaternions along the shorter arc, t in [0, 1] (clamped; NaN t propagates);
 * normalised linear interpolation when nearly parallel (dot > 0.9995). Inputs are not normalised. */
imuq_quat_f32_t imuq_quat_slerp_f32(imuq_quat_f32_t a, imuq_quat_f32_t b, float t);

#ifdef __cplusplus
}
#endif

#endif
