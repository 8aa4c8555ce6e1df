/** @file
 * Frame conventions and sensor mounting: the library's quaternions in the ENU, NED or NWU convention, and the 24
 * axis-aligned mountings of the sensor on the body. Integer-only Q16 twins (no float, Cortex-M0) and float twins.
 *
 * Q16 rounding of the quaternion functions here: every output component is a sum of +-input components times
 * 1, 1/sqrt(2) or 1/2, formed exactly and rounded once to nearest (ties away from zero), saturating at
 * IMUQ_Q16_MIN/IMUQ_Q16_MAX. With 1/sqrt(2) it is correctly rounded while the sum stays below 2^31 in magnitude
 * (every input component below 16384.0), and within 0.53 LSB of exact beyond. Vector functions are exact (axis
 * swaps and negations; -IMUQ_Q16_MIN saturates to IMUQ_Q16_MAX). The float twins round each sum and product once.
 * A convention or mounting value outside its enum is treated as the identity (ENU, IMUQ_MOUNT_PXPYPZ). */
#ifndef IMUQ_CONVENTION_H
#define IMUQ_CONVENTION_H

#include <stddef.h>
#include <stdint.h>
#include "imuq/types.h"
#include "imuq/sensor.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Earth and body frame convention. The library itself works in ENU: its quaternions rotate the body frame into
 * the earth frame x east, y north, z up, and the body frame is the (remapped) sensor's axes, read as x forward,
 * y left, z up (FLU). A convention describes the same attitude with other axes, both sides changed together:
 * - ENU: earth x east, y north, z up; body FLU (x forward, y left, z up). ROS REP-103. The identity.
 * - NED: earth x north, y east, z down; body FRD (x forward, y right, z down). MAVLink, PX4, ArduPilot.
 * - NWU: earth x north, y west, z up; body FLU.
 * Euler angles (ZYX: yaw, then pitch, then roll) of one attitude differ by convention: NED roll = ENU roll,
 * NED pitch = -ENU pitch, NED yaw = 90 deg - ENU yaw; NWU roll, pitch = ENU's, NWU yaw = ENU yaw - 90 deg.
 * A value outside the enum is treated as IMUQ_CONVENTION_ENU. */
typedef enum {
    IMUQ_CONVENTION_ENU = 0, /**< earth east-north-up, body forward-left-up: the library's own (identity) */
    IMUQ_CONVENTION_NED = 1, /**< earth north-east-down, body forward-right-down (aerospace, MAVLink) */
    IMUQ_CONVENTION_NWU = 2  /**< earth north-west-up, body forward-left-up */
} imuq_convention_t;

/** q (body -> earth, the library's ENU/FLU) as the same attitude in convention c (body -> earth of c). */
imuq_quat_q16_t imuq_quat_to_convention_q16(imuq_quat_q16_t q, imuq_convention_t c);
/** Inverse of imuq_quat_to_convention_q16: a quaternion of convention c back to the library's ENU/FLU. */
imuq_quat_q16_t imuq_quat_from_convention_q16(imuq_quat_q16_t q, imuq_convention_t c);
/** Roll, pitch, yaw (rad, ZYX as imuq_quat_to_euler_q16) of q in convention c. */
imuq_vec3_q16_t imuq_convention_euler_q16(imuq_quat_q16_t q, imuq_convention_t c);
/** An earth-frame vector of the library (ENU) in the earth axes of c (NED: (y, x, -z); NWU: (y, -x, z)). */
imuq_vec3_q16_t imuq_earth_to_convention_q16(imuq_vec3_q16_t v, imuq_convention_t c);
/** A body-frame vector of the library (FLU) in the body axes of c (NED: FRD (x, -y, -z); NWU: FLU). */
imuq_vec3_q16_t imuq_body_to_convention_q16(imuq_vec3_q16_t v, imuq_convention_t c);
/** Batch helper (bindings): n quaternions q16[4*i..] (w,x,y,z) through imuq_quat_to_convention_q16 into
 * out[4*i..] (neither may be NULL); out may be q16 (in place). Returns n. */
size_t imuq_quat_to_convention_run_q16(const int32_t *q16, size_t n, imuq_convention_t c, int32_t *out);

imuq_quat_f32_t imuq_quat_to_convention_f32(imuq_quat_f32_t q, imuq_convention_t c);   /**< float twin */
imuq_quat_f32_t imuq_quat_from_convention_f32(imuq_quat_f32_t q, imuq_convention_t c); /**< float twin */
/** float twin (Euler angles as imuq_quat_to_euler_f32) */
imuq_vec3_f32_t imuq_convention_euler_f32(imuq_quat_f32_t q, imuq_convention_t c);
imuq_vec3_f32_t imuq_earth_to_convention_f32(imuq_vec3_f32_t v, imuq_convention_t c);  /**< float twin */
imuq_vec3_f32_t imuq_body_to_convention_f32(imuq_vec3_f32_t v, imuq_convention_t c);   /**< float twin */
/** float twin (out may be q: in place) */
size_t imuq_quat_to_convention_run_f32(const float *q, size_t n, imuq_convention_t c, float *out);

/** Mounting of the sensor on the body: the body's x, y and z axes as signed sensor axes, P/N (+/-) then X/Y/Z for
 * body x, y, z in turn. IMUQ_MOUNT_PXNZPY: body x = +sensor X, body y = -sensor Z, body z = +sensor Y. These are
 * the 24 right-handed ones; a value outside them is treated as IMUQ_MOUNT_PXPYPZ (the identity). Remap the
 * samples before the filter (gyro and accelerometer alike) and its quaternion is the body's. */
typedef enum {
    IMUQ_MOUNT_PXPYPZ = 0,   /**< body x = +X, y = +Y, z = +Z (sensor axes): the identity */
    IMUQ_MOUNT_PXNYNZ,       /**< body x = +X, y = -Y, z = -Z (sensor axes) */
    IMUQ_MOUNT_PXPZNY,       /**< body x = +X, y = +Z, z = -Y (sensor axes) */
    IMUQ_MOUNT_PXNZPY,       /**< body x = +X, y = -Z, z = +Y (sensor axes) */
    IMUQ_MOUNT_NXPYNZ,       /**< body x = -X, y = +Y, z = -Z (sensor axes) */
    IMUQ_MOUNT_NXNYPZ,       /**< body x = -X, y = -Y, z = +Z (sensor axes) */
    IMUQ_MOUNT_NXPZPY,       /**< body x = -X, y = +Z, z = +Y (sensor axes) */
    IMUQ_MOUNT_NXNZNY,       /**< body x = -X, y = -Z, z = -Y (sensor axes) */
    IMUQ_MOUNT_PYPXNZ,       /**< body x = +Y, y = +X, z = -Z (sensor axes) */
    IMUQ_MOUNT_PYNXPZ,       /**< body x = +Y, y = -X, z = +Z (sensor axes) */
    IMUQ_MOUNT_PYPZPX,       /**< body x = +Y, y = +Z, z = +X (sensor axes) */
    IMUQ_MOUNT_PYNZNX,       /**< body x = +Y, y = -Z, z = -X (sensor axes) */
    IMUQ_MOUNT_NYPXPZ,       /**< body x = -Y, y = +X, z = +Z (sensor axes) */
    IMUQ_MOUNT_NYNXNZ,       /**< body x = -Y, y = -X, z = -Z (sensor axes) */
    IMUQ_MOUNT_NYPZNX,       /**< body x = -Y, y = +Z, z = -X (sensor axes) */
    IMUQ_MOUNT_NYNZPX,       /**< body x = -Y, y = -Z, z = +X (sensor axes) */
    IMUQ_MOUNT_PZPXPY,       /**< body x = +Z, y = +X, z = +Y (sensor axes) */
    IMUQ_MOUNT_PZNXNY,       /**< body x = +Z, y = -X, z = -Y (sensor axes) */
    IMUQ_MOUNT_PZPYNX,       /**< body x = +Z, y = +Y, z = -X (sensor axes) */
    IMUQ_MOUNT_PZNYPX,       /**< body x = +Z, y = -Y, z = +X (sensor axes) */
    IMUQ_MOUNT_NZPXNY,       /**< body x = -Z, y = +X, z = -Y (sensor axes) */
    IMUQ_MOUNT_NZNXPY,       /**< body x = -Z, y = -X, z = +Y (sensor axes) */
    IMUQ_MOUNT_NZPYPX,       /**< body x = -Z, y = +Y, z = +X (sensor axes) */
    IMUQ_MOUNT_NZNYNX,       /**< body x = -Z, y = -Y, z = -X (sensor axes) */
    IMUQ_MOUNT_COUNT         /**< the number of mountings (24), not a mounting */
} imuq_mount_t;

/** A sensor-axes vector in body axes (exact; -IMUQ_Q16_MIN saturates to IMUQ_Q16_MAX). */
imuq_vec3_q16_t imuq_mount_remap_q16(imuq_vec3_q16_t v, imuq_mount_t m);
/** A raw sample (accelerometer and gyro counts) in body axes; a negated -32768 saturates to 32767, which the
 * filter still counts as a saturated axis. */
imuq_raw_t imuq_mount_remap_raw(imuq_raw_t raw, imuq_mount_t m);
/** The mounting as a rotation: q_body = q_sensor (x) imuq_mount_quat_q16(m), where q_sensor is the attitude of the
 * sensor's own axes (the filter fed unremapped samples); its components are 0, +-1, +-1/2 or +-1/sqrt(2) (46341). */
imuq_quat_q16_t imuq_mount_quat_q16(imuq_mount_t m);
imuq_vec3_f32_t imuq_mount_remap_f32(imuq_vec3_f32_t v, imuq_mount_t m); /**< float twin */
imuq_quat_f32_t imuq_mount_quat_f32(imuq_mount_t m);                 /**< float twin */

#ifdef __cplusplus
}
#endif

#endif
