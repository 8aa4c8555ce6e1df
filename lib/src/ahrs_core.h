/* Private: the integer bookkeeping both filter twins share (settings clamping, dt, timers, flags, rest timer). */
#ifndef IMUQ_AHRS_CORE_H
#define IMUQ_AHRS_CORE_H

#include "imuq/ahrs.h"
#include "fixed.h"

/* A phase of either twin, out of line (GCC): each reads as the update's step in a profile, costs one call, and
 * has its own stack frame, so the update's stack is the deepest phase's, not their sum. */
#if defined(__GNUC__)
#define PHASE static __attribute__((noinline))
#else
#define PHASE static
#endif

/* Flags that persist from sample to sample; the others describe one sample. */
#define IMUQ_AHRS_STATE_FLAGS (IMUQ_AHRS_FLAG_INITIALISED | IMUQ_AHRS_FLAG_STARTUP | IMUQ_AHRS_FLAG_RECOVERING | \
                               IMUQ_AHRS_FLAG_AT_REST | IMUQ_AHRS_FLAG_CALIBRATING | IMUQ_AHRS_FLAG_BIAS_LIMIT)
/* BIAS_LIMIT set (at_limit != 0: a bias component at its clamp after an estimator block) or cleared. */
#define IMUQ_AHRS_BIAS_LIMIT(fl, at_limit) \
    (((fl) & ~IMUQ_AHRS_FLAG_BIAS_LIMIT) | ((at_limit) ? IMUQ_AHRS_FLAG_BIAS_LIMIT : 0u))

/* Clamp every setting into its documented range (the ranges keep all derived arithmetic free of overflow). */
void imuq_ahrs_settings_clamp(imuq_ahrs_settings_t *s);
/* Reset the bookkeeping: flags 0, timers 0; takes the integer settings it needs from *s (clamped). */
void imuq_ahrs_core_reset(imuq_ahrs_core_t *c, const imuq_ahrs_settings_t *s);
/* The per-sample bookkeeping (begin, tick, cal_take) is inline here: each twin calls it once per sample, from
 * one or two places, and a call costs as much as the work. */
/* Start of an update: the state flags of the last sample, DT_ZERO / DT_CLAMPED; *dt_us is clamped in place.
 * Returns the flag word for this sample. */
static inline uint32_t imuq_ahrs_core_begin(const imuq_ahrs_core_t *c, uint32_t *dt_us)
{
    uint32_t fl = c->flags & IMUQ_AHRS_STATE_FLAGS;
    if (*dt_us == 0) fl |= IMUQ_AHRS_FLAG_DT_ZERO;
    if (*dt_us > c->dt_max_us) {
        *dt_us = c->dt_max_us;
        fl |= IMUQ_AHRS_FLAG_DT_CLAMPED;
    }
    return fl;
}
/* The filter was initialised by this sample: the start-up period (tau_acc_us, set by reset) begins. */
uint32_t imuq_ahrs_core_initialised(imuq_ahrs_core_t *c, uint32_t fl);
/* Start-up averaging, once per inclination block: the first tau_rest_us of blocks (at least one) set the
 * inclination low-pass to their running mean instead of filtering; returns the number of blocks in that mean
 * including this one, 0 once past. */
uint32_t imuq_ahrs_core_average(imuq_ahrs_core_t *c);
/* Linear-acceleration level, once per inclination block: counts the blocks in it (saturating at 65535) and
 * returns the count including this one: its low-pass is their running mean until that is shorter than tau_acc. */
uint32_t imuq_ahrs_core_lin_n(imuq_ahrs_core_t *c);
/* *d = *s (settings; a byte loop, no memcpy) */
void imuq_ahrs_settings_copy(imuq_ahrs_settings_t *d, const imuq_ahrs_settings_t *s);
/* Rest timer, once per inclination block: still over the block (block_us) -> AT_REST once still for
 * rest_time_us in a row. */
uint32_t imuq_ahrs_core_rest(imuq_ahrs_core_t *c, uint32_t fl, int still, uint32_t block_us);
/* Gyro saturation: starts (or extends) a recovery period. */
uint32_t imuq_ahrs_core_saturated(imuq_ahrs_core_t *c, uint32_t fl);
/* The two blocks: an inclination block (inclination_period_us, or IMUQ_AHRS_SUB_MAX_SAMPLES samples) and, ending
 * with one, the estimator block (estimator_period_us, or IMUQ_AHRS_EST_MAX_SAMPLES samples): the bounds keep the
 * integer sums of a block in range. Adds this sample (dt_us; accel_ok: a usable accelerometer sample) and
 * returns IMUQ_AHRS_END_SUB and/or IMUQ_AHRS_END_EST when a block is complete; the caller runs it and calls
 * imuq_ahrs_core_sub_done / _est_done. */
#define IMUQ_AHRS_SUB_MAX_SAMPLES 64u
#define IMUQ_AHRS_EST_MAX_SAMPLES 2048u
#define IMUQ_AHRS_END_SUB 1
#define IMUQ_AHRS_END_EST 2
static inline int imuq_ahrs_core_tick(imuq_ahrs_core_t *c, uint32_t fl, uint32_t dt_us, int accel_ok)
{
    int end = 0;
    c->sub_time = fx_add_sat32(c->sub_time, dt_us);
    c->sub_n++;
    if (accel_ok) c->sub_na++;
    c->sub_flags = (uint16_t)(c->sub_flags | (fl & 0xFFFFu));
    c->est_n++;
    if (c->sub_time >= c->sub_us || c->sub_n >= IMUQ_AHRS_SUB_MAX_SAMPLES) {
        end = IMUQ_AHRS_END_SUB;
        c->est_time = fx_add_sat32(c->est_time, c->sub_time);
        if (c->est_time >= c->est_us || c->est_n + IMUQ_AHRS_SUB_MAX_SAMPLES > IMUQ_AHRS_EST_MAX_SAMPLES) {
            end |= IMUQ_AHRS_END_EST;
        }
    }
    return end;
}
/* The deferred block work: at a block's end the twin runs its rest step, latches its sums and calls this with
 * the block flags bfl: the inclination steps are then due at the next updates (incl_pend), the estimator's steps at
 * the updates after it, one per update (est_stage 1, 2, ...), each before the next block needs it (a twin
 * finishes what is still due at a block's end first: at low sample rates, when a block has too few samples). */
void imuq_ahrs_core_latch(imuq_ahrs_core_t *c, int end, uint32_t bfl);
/* The latched estimator block's next step (and advances to the one after), its index in *idx: NONE when none
 * is due; ROW_BIAS, ROW_SCALE (the bias and scale halves of regressor row idx = 0, 1), PREPARE; per measurement
 * idx (idx < 3 at rest, < 2 in motion, none while recovering or saturated) PH_BIAS, PH_SCALE (the innovation,
 * P h and h P h + w, the bias block's part, then the scale block's), KG_BIAS, KG_SCALE (the gain and update of
 * either block); FINISH (the clamps, BIAS_LIMIT); ADAPT_TILT, ADAPT_RATE (the time constant; the last). */
#define IMUQ_AHRS_STEP_NONE 0
#define IMUQ_AHRS_STEP_ROW_BIAS 1
#define IMUQ_AHRS_STEP_ROW_SCALE 2
#define IMUQ_AHRS_STEP_PREPARE 3
#define IMUQ_AHRS_STEP_PH_BIAS 4
#define IMUQ_AHRS_STEP_PH_SCALE 5
#define IMUQ_AHRS_STEP_KG_BIAS 6
#define IMUQ_AHRS_STEP_KG_SCALE 7
#define IMUQ_AHRS_STEP_FINISH 8
#define IMUQ_AHRS_STEP_ADAPT_TILT 9
#define IMUQ_AHRS_STEP_ADAPT_RATE 10
int imuq_ahrs_core_est_step(imuq_ahrs_core_t *c, int *idx);
void imuq_ahrs_core_sub_done(imuq_ahrs_core_t *c);
void imuq_ahrs_core_est_done(imuq_ahrs_core_t *c);
/* End of an update: counts the start-up and recovery periods down; stores and returns the flags (the body in
 * line, for a twin's hot path where a call per sample shows; imuq_ahrs_core_end is it out of line). */
static inline uint32_t imuq_ahrs_core_end_inline(imuq_ahrs_core_t *c, uint32_t fl, uint32_t dt_us, int saturated)
{
    if (fl & IMUQ_AHRS_FLAG_STARTUP) {
        if (c->startup_left > dt_us) c->startup_left -= dt_us;
        else { c->startup_left = 0; fl &= ~IMUQ_AHRS_FLAG_STARTUP; }
    }
    if ((fl & IMUQ_AHRS_FLAG_RECOVERING) && !saturated) {
        if (c->recovery_left > dt_us) c->recovery_left -= dt_us;
        else { c->recovery_left = 0; fl &= ~IMUQ_AHRS_FLAG_RECOVERING; }
    }
    c->flags = fl;
    return fl;
}
uint32_t imuq_ahrs_core_end(imuq_ahrs_core_t *c, uint32_t fl, uint32_t dt_us, int saturated);
/* Calibration bookkeeping: start (sets CALIBRATING), take one sample (returns 1 if it is to be accumulated),
 * finish (clears CALIBRATING; returns the sample count or IMUQ_AHRS_CAL_NOT_STARTED / _TOO_FEW). */
void imuq_ahrs_core_cal_start(imuq_ahrs_core_t *c);
static inline int imuq_ahrs_core_cal_take(imuq_ahrs_core_t *c, uint32_t fl)
{
    if (!(fl & IMUQ_AHRS_FLAG_CALIBRATING) || c->cal_n >= IMUQ_AHRS_CAL_MAX_SAMPLES) return 0;
    c->cal_n++;
    return 1;
}
int32_t imuq_ahrs_core_cal_finish(imuq_ahrs_core_t *c);

#endif
