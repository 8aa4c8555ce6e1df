/* Private: the heading module's integer bookkeeping both twins share (heading.c): settings, the disturbance and
 * new-field state machine, the magnetometer's dt. */
#ifndef IMUQ_HEADING_CORE_H
#define IMUQ_HEADING_CORE_H

#include <stdint.h>
#include "imuq/heading.h"

/* What a twin does with a sample after imuq_heading_core_step (bits). */
#define IMUQ_HEADING_DO_REF     1u /* learn the reference from the low-passed norm and dip */
#define IMUQ_HEADING_DO_CAND    2u /* learn the candidate from them */
#define IMUQ_HEADING_DO_RESTART 4u /* restart the candidate at them */
#define IMUQ_HEADING_DO_TAKE    8u /* take the candidate as the reference (after DO_CAND) */

/* Internal state bit in imuq_heading_core_t.flags (never returned): a new field was accepted, the heading test
 * waits until the heading agrees with it. */
#define IMUQ_HEADING_REACQUIRE 0x8000u
/* The public flags of a state's flags field. */
#define IMUQ_HEADING_PUBLIC 0x00FFu

/* Clamp *s to the documented ranges (heading.h). */
void imuq_heading_settings_clamp(imuq_heading_settings_t *s);
/* Reset the bookkeeping from clamped settings. */
void imuq_heading_core_init(imuq_heading_core_t *c, const imuq_heading_settings_t *s);
/* The dt a usable sample integrates: the skipped samples' time added, clamped to 1 s (DT_CLAMPED in flags). */
uint32_t imuq_heading_core_dt(imuq_heading_core_t *c, uint32_t dt_us, uint32_t *flags);
/* A stuck sensor: 1 when hash (of the sample's bits) repeats the last one's IMUQ_HEADING_STUCK_REPEATS times. */
int imuq_heading_core_stuck(imuq_heading_core_t *c, uint16_t hash);
/* A skipped sample: its dt is kept for the next used one; returns the flags (REJECTED, the state flags kept). */
uint32_t imuq_heading_core_skip(imuq_heading_core_t *c, uint32_t dt_us);
/* The state machine for one used sample: in_ref (within the reference's tolerances), in_cand (the candidate's),
 * turning, far (the heading off the field by the heading tolerance or more); updates DISTURBED / VALID /
 * NEW_FIELD in *flags and the timers (the first field taken while far restarts the fast start); returns the
 * IMUQ_HEADING_DO_* bits. */
unsigned imuq_heading_core_step(imuq_heading_core_t *c, int in_ref, int in_cand, int turning, int far,
                                uint32_t dt, uint32_t *flags);
/* The heading test applies (a field accepted and the heading re-acquired since). */
int imuq_heading_core_heading_test(const imuq_heading_core_t *c, uint32_t flags);

#endif
