/** @file
 * Gyro integration, integer path: exact rotation for a rate held constant over each step, Q2.30 state. */
#ifndef IMUQ_INTEGRATE_Q16_H
#define IMUQ_INTEGRATE_Q16_H

#include <stddef.h>
#include <stdint.h>
#include "imuq/types.h"
#include "imuq/sensor.h"

#ifdef __cplusplus
extern "C" {
#endif

/** State: the orientation as a Q2.30 quaternion (w,x,y,z; 14 bits finer than the Q16 API) plus the rounding
 * residues of the three half-angle increments, carried to the next step so that no fraction of a slow rotation is
 * lost (residue biased by 2^31, units of 2^-62 rad). Caller-allocated; touch only through the functions. */
typedef struct {
    int32_t q[4];        /**< orientation w, x, y, z, Q2.30, unit */
    uint32_t res[3];     /**< rounding residues of the x, y, z half-angles (biased by 2^31, 2^-62 rad) */
    uint32_t since;      /**< steps since the last renormalisation */
} imuq_integrate_q16_t;

/** Steps longer than this are applied as successive sub-steps of at most this length (same rate; exact for a
 * constant rate, since rotations about one axis commute). */
#define IMUQ_INTEGRATE_Q16_MAX_STEP_US 10000u
/** Longer dt is clamped to this (1 s). */
#define IMUQ_INTEGRATE_Q16_MAX_DT_US 1000000u

/** Start at q0 (normalised here, any scale; a zero quaternion gives the identity). Residues cleared. */
void imuq_integrate_init_q16(imuq_integrate_q16_t *s, imuq_quat_q16_t q0);
/** Same from a Q2.30 quaternion q30[0..3] = w, x, y, z (normalised, any scale; zero -> identity). */
void imuq_integrate_init_q30_q16(imuq_integrate_q16_t *s, const int32_t q30[4]);

/** One step: the body rate `rate` (rad/s x 2^25, see sensor.h) held constant for dt_us microseconds.
 * q <- q (x) (cos|h|, sin|h| h/|h|) with h = rate*dt/2, computed as q + q (x) (0, tan|h| h/|h|) (the same rotation,
 * tan by its series to h^6, relative error < 1e-9 for |h| <= 0.02 rad; below |h| = 2^-11 rad per axis the series
 * is dropped: it adds less than 0.2 LSB) followed by a first-order renormalisation (each step where |h| reaches
 * 2^-11, else every 16th step: a step of |h| grows |q|^2 by |h|^2, below 2^-20 LSB then).
 * Rounding: half-angles carry their residue (exact sums), each quaternion component is rounded once per step
 * (to nearest, ties away from zero). dt_us = 0 leaves the state unchanged; dt_us is clamped to
 * IMUQ_INTEGRATE_Q16_MAX_DT_US. |rate| components up to 2^31-1 (64 rad/s) are valid. Returns the dt used. */
uint32_t imuq_integrate_step_q16(imuq_integrate_q16_t *s, imuq_rate25_t rate, uint32_t dt_us);

/** Orientation in Q16.16 (Q2.30 rounded to nearest, ties away from zero). */
imuq_quat_q16_t imuq_integrate_get_q16(const imuq_integrate_q16_t *s);
/** Orientation in Q2.30 into q30[0..3] = w, x, y, z. */
void imuq_integrate_get_q30_q16(const imuq_integrate_q16_t *s, int32_t q30[4]);

/** sizeof(imuq_integrate_q16_t), for bindings. */
size_t imuq_integrate_state_size_q16(void);
/** Batch helper (binding and tests): n steps with rate25[3*i..3*i+2] over dt_us[i], each as imuq_integrate_step_q16;
 * after step i the Q16 quaternion goes to out_q16[4*i..4*i+3] (out_q16 may be NULL). Returns n. */
size_t imuq_integrate_run_q16(imuq_integrate_q16_t *s, const int32_t *rate25, const uint32_t *dt_us, size_t n,
                         int32_t *out_q16);

#ifdef __cplusplus
}
#endif

#endif
