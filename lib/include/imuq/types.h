/** @file
 * imuq value types: quaternion, 3-vector and 3x3 matrix, in float and Q16.16, passed by value. */
#ifndef IMUQ_TYPES_H
#define IMUQ_TYPES_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/** Q16.16 fixed point: value = raw / 65536, range [-32768, 32768 - 2^-16], resolution 2^-16 (1.5e-5). */
typedef int32_t imuq_q16_t;

/** Quaternion w + xi + yj + zk (Hamilton), float; a unit quaternion rotates body frame to earth frame (ENU). */
typedef struct {
    float w; /**< real (scalar) part */
    float x; /**< i component */
    float y; /**< j component */
    float z; /**< k component */
} imuq_quat_f32_t;
/** Quaternion w + xi + yj + zk (Hamilton) in Q16.16; the same convention as imuq_quat_f32_t (1.0 = 65536). */
typedef struct {
    imuq_q16_t w; /**< real (scalar) part, Q16.16 */
    imuq_q16_t x; /**< i component, Q16.16 */
    imuq_q16_t y; /**< j component, Q16.16 */
    imuq_q16_t z; /**< k component, Q16.16 */
} imuq_quat_q16_t;

/** 3-vector, float; units are those of the function that takes or returns it. */
typedef struct {
    float x; /**< x component */
    float y; /**< y component */
    float z; /**< z component */
} imuq_vec3_f32_t;
/** 3-vector in Q16.16; units are those of the function that takes or returns it. */
typedef struct {
    imuq_q16_t x; /**< x component, Q16.16 */
    imuq_q16_t y; /**< y component, Q16.16 */
    imuq_q16_t z; /**< z component, Q16.16 */
} imuq_vec3_q16_t;

/** Row-major 3x3 matrix, float: m[3*row + col]. */
typedef struct { float m[9]; /**< elements, m[3*row + col] */ } imuq_mat3_f32_t;
/** Row-major 3x3 matrix in Q16.16: m[3*row + col]. */
typedef struct { imuq_q16_t m[9]; /**< elements, m[3*row + col], Q16.16 */ } imuq_mat3_q16_t;

#ifdef __cplusplus
}
#endif

#endif
