/** @file
 * Gyro integration, float path: exact rotation for a rate held constant over each step. */
#ifndef IMUQ_INTEGRATE_F32_H
#define IMUQ_INTEGRATE_F32_H

#include <stddef.h>
#include <stdint.h>
#include "imuq/types.h"

#ifdef __cplusplus
extern "C" {
#endif

/** State: unit quaternion plus the compensation terms of a compensated (Kahan) sum of the per-step increments, so
 * that slow rotations are not lost to float rounding. Caller-allocated; touch only through the functions. */
typedef struct {
    imuq_quat_f32_t q; /**< orientation, body -> reference, unit */
    float c[4];        /**< Kahan compensation of w, x, y, z */
} imuq_integrate_f32_t;

/** Steps longer than this are applied as successive sub-steps of at most this length (same rate). */
#define IMUQ_INTEGRATE_F32_MAX_STEP_US 10000u
/** Longer dt is clamped to this (1 s). */
#define IMUQ_INTEGRATE_F32_MAX_DT_US 1000000u

/** Start at q0, normalised; |q0|^2 zero or not finite (a NaN/Inf component, or squares overflowing float) gives
 * the identity. Compensation cleared. */
void imuq_integrate_init_f32(imuq_integrate_f32_t *s, imuq_quat_f32_t q0);
/** One step: body rate (rad/s) constant over dt_us: q <- q (x) (1, tan|h| h/|h|) normalised, h = rate*dt/2
 * (the exact rotation; tan by its series to h^6, steps > IMUQ_INTEGRATE_F32_MAX_STEP_US split). dt_us = 0 or a
 * non-finite rate leaves the state unchanged (returns 0); dt_us is clamped to IMUQ_INTEGRATE_F32_MAX_DT_US. Returns
 * the dt used. */
uint32_t imuq_integrate_step_f32(imuq_integrate_f32_t *s, imuq_vec3_f32_t rate, uint32_t dt_us);
/** The orientation (unit quaternion). */
imuq_quat_f32_t imuq_integrate_get_f32(const imuq_integrate_f32_t *s);
size_t imuq_integrate_state_size_f32(void); /**< sizeof(imuq_integrate_f32_t), for bindings */
/** Batch helper: rate[3*i..] (rad/s) over dt_us[i], each as imuq_integrate_step_f32; out[4*i..] (w,x,y,z) gets q
 * after step i (out may be NULL). Returns n. */
size_t imuq_integrate_run_f32(imuq_integrate_f32_t *s, const float *rate, const uint32_t *dt_us, size_t n, float *out);

#ifdef __cplusplus
}
#endif

#endif
