/* The heading module's integer bookkeeping both twins share: settings, the disturbance and new-field state
 * machine (heading.h), the magnetometer's dt. */
#include <stddef.h>
#include "heading_core.h"
#include "fixed.h"

const imuq_heading_settings_t imuq_heading_settings_default_value = IMUQ_HEADING_SETTINGS_DEFAULT;

void imuq_heading_settings_default(imuq_heading_settings_t *s) { *s = imuq_heading_settings_default_value; }

size_t imuq_heading_settings_size(void) { return sizeof(imuq_heading_settings_t); }

static uint32_t clampu(uint32_t v, uint32_t lo, uint32_t hi) { return v < lo ? lo : (v > hi ? hi : v); }

#define MAX_DT_US 1000000u /* a longer gap between magnetometer samples is integrated as 1 s */

/* The ranges of the settings, tau_mag_us to heading_tol_mdeg in declaration order (imuq/heading.h): one run of
 * uint32 (checked below), clamped by one loop (for flash). current_tau_us: 0 (no low-pass) or [1 ms, 10 s]. */
#define N_RANGES 10
static const uint32_t RANGE[N_RANGES][2] = {
    {100000u, 600000000u}, {1000u, 10000000u}, {1000000u, 600000000u}, /* tau_mag, current_tau, ref_tau */
    {1u, 100u}, {500u, 90000u}, {0u, 60000000u},                       /* norm_tol, dip_tol, undisturbed */
    {1000000u, 600000000u}, {0u, 600000000u}, {0u, 1000000u},          /* new_field, new_field_first, rate */
    {1000u, 180000u}};                                                 /* heading_tol */
typedef char imuq_heading_settings_run_check[offsetof(imuq_heading_settings_t, heading_tol_mdeg) -
                                             offsetof(imuq_heading_settings_t, tau_mag_us) == 4 * (N_RANGES - 1)
                                             ? 1 : -1];

void imuq_heading_settings_clamp(imuq_heading_settings_t *s)
{
    unsigned char *base = (unsigned char *)s + offsetof(imuq_heading_settings_t, tau_mag_us);
    const int no_lowpass = s->current_tau_us == 0u;
    int i;
    for (i = 0; i < N_RANGES; i++) {
        uint32_t *v = (uint32_t *)(void *)(base + 4 * i);
        *v = clampu(*v, RANGE[i][0], RANGE[i][1]);
    }
    if (no_lowpass) s->current_tau_us = 0u;
}

/* us (<= 600 s) in 10 ms, rounded */
static uint16_t cs_of(uint32_t us) { return (uint16_t)((us + 5000u) / 10000u); }

/* mdeg (<= 180 000) -> rad x 2^13: x round(2^40 pi / 180000) / 2^27, rounded */
#if (defined(__ARM_ARCH_6M__) || defined(__AVR__)) && defined(__GNUC__)
__attribute__((noinline)) /* the 64-bit product once (flash) */
#endif
static uint16_t rad13_of(uint32_t mdeg) { return (uint16_t)(((uint64_t)mdeg * 19188373u + ((uint64_t)1 << 26)) >> 27); }

void imuq_heading_core_init(imuq_heading_core_t *c, const imuq_heading_settings_t *s)
{
    unsigned char *z = (unsigned char *)c;
    size_t k;
    for (k = 0; k < sizeof *c; k++) z[k] = 0u; /* the timers, flags, the candidate's heading, the stuck test */
    c->und_set_cs = cs_of(s->undisturbed_us);
    c->new_cs = cs_of(s->new_field_us);
    c->new_first_cs = cs_of(s->new_field_first_us);
    c->start_n = 1u;
    c->norm_tol_pct = (uint8_t)s->norm_tol_pct;
    c->dip_tol13 = rad13_of(s->dip_tol_mdeg);
    c->hd_tol13 = rad13_of(s->heading_tol_mdeg);
}


uint32_t imuq_heading_core_dt(imuq_heading_core_t *c, uint32_t dt_us, uint32_t *flags)
{
    uint32_t dt = fx_add_sat32(c->pend_us, dt_us);
    c->pend_us = 0u;
    if (dt > MAX_DT_US) {
        dt = MAX_DT_US;
        *flags |= IMUQ_HEADING_FLAG_DT_CLAMPED;
    }
    return dt;
}

uint32_t imuq_heading_core_skip(imuq_heading_core_t *c, uint32_t dt_us)
{
    c->pend_us = fx_add_sat32(c->pend_us, dt_us);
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
        c->und_us = fx_add_sat32(c->und_us, dt);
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
        else if (turning || !(f & IMUQ_HEADING_FLAG_VALID)) c->cand_us = fx_add_sat32(c->cand_us, dt);
        /* (the first field needs no turning: there is nothing else to go by, and a body that never turns fast,
         * a vehicle, a hovering drone, would never have a heading) */
        act |= IMUQ_HEADING_DO_CAND;
        if ((f & IMUQ_HEADING_FLAG_DISTURBED) &&
            (c->cand_us >= (uint32_t)c->new_cs * 10000u ||
             (!(f & IMUQ_HEADING_FLAG_VALID) && c->cand_us >= (uint32_t)c->new_first_cs * 10000u))) {
            act |= IMUQ_HEADING_DO_TAKE;
            /* the first field, and the heading off it by half the heading tolerance or more (far): the heading so
             * far was the gyro's (or half-gain steps towards fields never accepted): the fast start begins again */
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
