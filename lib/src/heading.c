/* The heading module's integer bookkeeping both twins share: settings, the disturbance and new-field state
 * machine (heading.h), the magnetometer's dt. */
#include "heading_core.h"

const imuq_heading_settings_t imuq_heading_settings_default_value = IMUQ_HEADING_SETTINGS_DEFAULT;

void imuq_heading_settings_default(imuq_heading_settings_t *s) { *s = imuq_heading_settings_default_value; }

size_t imuq_heading_settings_size(void) { return sizeof(imuq_heading_settings_t); }

static uint32_t clampu(uint32_t v, uint32_t lo, uint32_t hi) { return v < lo ? lo : (v > hi ? hi : v); }

#define MAX_DT_US 1000000u /* a longer gap between magnetometer samples is integrated as 1 s */

void imuq_heading_settings_clamp(imuq_heading_settings_t *s)
{
    s->tau_mag_us = clampu(s->tau_mag_us, 100000u, 600000000u);
    /* 0 (no low-pass) or [1 ms, 10 s] */
    if (s->current_tau_us != 0u) s->current_tau_us = clampu(s->current_tau_us, 1000u, 10000000u);
    s->ref_tau_us = clampu(s->ref_tau_us, 1000000u, 600000000u);
    s->norm_tol_pct = clampu(s->norm_tol_pct, 1u, 100u);
    s->dip_tol_mdeg = clampu(s->dip_tol_mdeg, 500u, 90000u);
    s->undisturbed_us = clampu(s->undisturbed_us, 0u, 60000000u);
    s->new_field_us = clampu(s->new_field_us, 1000000u, 600000000u);
    s->new_field_first_us = clampu(s->new_field_first_us, 0u, 600000000u);
    s->new_field_rate_mdps = clampu(s->new_field_rate_mdps, 0u, 1000000u);
    s->heading_tol_mdeg = clampu(s->heading_tol_mdeg, 1000u, 180000u);
}

void imuq_heading_core_init(imuq_heading_core_t *c, const imuq_heading_settings_t *s)
{
    c->flags = 0u;
    c->cand_hd13 = 0;
    c->last_hash = 0u;
    c->repeats = 0u;
    c->und_us = 0u;
    c->cand_us = 0u;
    c->pend_us = 0u;
    c->und_set_cs = (uint16_t)((s->undisturbed_us + 5000u) / 10000u);
    c->new_cs = (uint16_t)((s->new_field_us + 5000u) / 10000u);
    c->new_first_cs = (uint16_t)((s->new_field_first_us + 5000u) / 10000u);
    c->start_n = 1u;
    c->norm_tol_pct = (uint8_t)s->norm_tol_pct;
    /* mdeg -> rad x 2^13: x round(2^40 pi / 180000) / 2^27, rounded */
    c->dip_tol13 = (uint16_t)(((uint64_t)s->dip_tol_mdeg * 19188373u + ((uint64_t)1 << 26)) >> 27);
    c->hd_tol13 = (uint16_t)(((uint64_t)s->heading_tol_mdeg * 19188373u + ((uint64_t)1 << 26)) >> 27);
}

static uint32_t add_sat(uint32_t a, uint32_t b) { return a > UINT32_MAX - b ? UINT32_MAX : a + b; }

uint32_t imuq_heading_core_dt(imuq_heading_core_t *c, uint32_t dt_us, uint32_t *flags)
{
    uint32_t dt = add_sat(c->pend_us, dt_us);
    c->pend_us = 0u;
    if (dt > MAX_DT_US) {
        dt = MAX_DT_US;
        *flags |= IMUQ_HEADING_FLAG_DT_CLAMPED;
    }
    return dt;
}

uint32_t imuq_heading_core_skip(imuq_heading_core_t *c, uint32_t dt_us)
{
    c->pend_us = add_sat(c->pend_us, dt_us);
    c->flags = (uint16_t)((c->flags & (IMUQ_HEADING_FLAG_VALID | IMUQ_HEADING_FLAG_DISTURBED | IMUQ_HEADING_REACQUIRE)) |
                          IMUQ_HEADING_FLAG_REJECTED);
    return c->flags & IMUQ_HEADING_PUBLIC;
}

int imuq_heading_core_stuck(imuq_heading_core_t *c, uint16_t hash)
{
    if (hash == c->last_hash) {
        if (c->repeats < UINT8_MAX) c->repeats++;
    } else {
        c->repeats = 0u;
    }
    c->last_hash = hash;
    return c->repeats >= IMUQ_HEADING_STUCK_REPEATS;
}

unsigned imuq_heading_core_step(imuq_heading_core_t *c, int in_ref, int in_cand, int turning, int far,
                                uint32_t dt, uint32_t *flags)
{
    unsigned act = 0u;
    uint32_t f = *flags;
    if (in_ref) {
        c->und_us = add_sat(c->und_us, dt);
        if (c->und_us >= (uint32_t)c->und_set_cs * 10000u) {
            f &= ~IMUQ_HEADING_FLAG_DISTURBED;
            act |= IMUQ_HEADING_DO_REF;
        }
    } else {
        c->und_us = 0u;
        f |= IMUQ_HEADING_FLAG_DISTURBED;
    }
    if (in_cand) {
        /* evidence for a new field only while the reference is rejected (else a disturbance that keeps the
         * norm and dip would be taken at once on the undisturbed time before it) */
        if (!(f & IMUQ_HEADING_FLAG_DISTURBED)) c->cand_us = 0u;
        else if (turning || !(f & IMUQ_HEADING_FLAG_VALID)) c->cand_us = add_sat(c->cand_us, dt);
        /* (the first field needs no turning: there is nothing else to go by, and a body that never turns fast,
         * a vehicle, a hovering drone, would never have a heading) */
        act |= IMUQ_HEADING_DO_CAND;
        if ((f & IMUQ_HEADING_FLAG_DISTURBED) &&
            (c->cand_us >= (uint32_t)c->new_cs * 10000u ||
             (!(f & IMUQ_HEADING_FLAG_VALID) && c->cand_us >= (uint32_t)c->new_first_cs * 10000u))) {
            act |= IMUQ_HEADING_DO_TAKE;
            /* the first field: the heading so far was the gyro's alone (or a fast start towards fields that were
             * never accepted), so it starts again towards this one */
            /* the first field, and the heading off it by more than the tolerance: the heading so far was the gyro's
             * (or a fast start towards a field that was never accepted): the fast start begins again */
            if (far && !(f & IMUQ_HEADING_FLAG_VALID)) c->start_n = 1u;
            f = (f & ~IMUQ_HEADING_FLAG_DISTURBED) | IMUQ_HEADING_FLAG_VALID | IMUQ_HEADING_FLAG_NEW_FIELD;
            c->und_us = (uint32_t)c->und_set_cs * 10000u;
            c->cand_us = 0u; /* the next new field needs its own evidence */
            f |= IMUQ_HEADING_REACQUIRE;
        }
    } else {
        c->cand_us = 0u;
        act |= IMUQ_HEADING_DO_RESTART;
    }
    *flags = f;
    return act;
}

int imuq_heading_core_heading_test(const imuq_heading_core_t *c, uint32_t flags)
{
    (void)c;
    return (flags & IMUQ_HEADING_FLAG_VALID) && !(flags & IMUQ_HEADING_REACQUIRE);
}
