/* 6-axis attitude filter: the defaults and the integer bookkeeping both twins share (ahrs_core.h). */
#include "ahrs_core.h"
#include "fixed.h"

const imuq_ahrs_settings_t imuq_ahrs_settings_default_value = IMUQ_AHRS_SETTINGS_DEFAULT;

void imuq_ahrs_settings_default(imuq_ahrs_settings_t *s) { imuq_ahrs_settings_copy(s, &imuq_ahrs_settings_default_value); }
/* byte by byte (no memcpy for the struct copy on small targets: none else needs it) */
void imuq_ahrs_settings_copy(imuq_ahrs_settings_t *d, const imuq_ahrs_settings_t *s)
{
    unsigned char *o = (unsigned char *)d;
    const unsigned char *i = (const unsigned char *)s;
    size_t k;
    for (k = 0; k < sizeof *d; k++) o[k] = i[k];
}
size_t imuq_ahrs_settings_size(void) { return sizeof(imuq_ahrs_settings_t); }

static uint32_t clampu(uint32_t v, uint32_t lo, uint32_t hi) { return v < lo ? lo : (v > hi ? hi : v); }

/* The ranges of the uint32 settings, tau_acc_us to dt_max_us in declaration order (imuq/ahrs.h), each end as
 * d x 10^e in one byte, R(d, e) = 16 d + e; PREV: the setting declared just before (clamped first). */
#define R(d, e) (16 * (d) + (e))
#define PREV 0xFF
#define N_RANGES 19
static const unsigned char RANGE[N_RANGES][2] = {
    {R(1, 5), R(6, 7)}, {R(1, 4), PREV},     /* tau_acc_us, tau_rest_us */
    {R(1, 2), R(1, 4)}, {R(1, 1), R(1, 4)}, {R(1, 0), R(1, 4)}, {R(1, 0), R(1, 4)}, /* bias sigmas, walk */
    {R(1, 2), R(5, 4)}, {R(1, 1), R(1, 5)},  /* bias_max_mdps, motion_clip_mdps */
    {R(0, 0), R(5, 4)}, {R(0, 0), R(1, 5)}, {R(0, 0), R(1, 5)}, /* scale sigma, walk, max */
    {R(1, 0), R(1, 5)}, {R(1, 0), R(1, 3)}, {R(0, 0), R(6, 7)}, {R(1, 4), R(1, 7)}, /* rest */
    {R(0, 0), R(6, 7)},                      /* recovery_us */
    {R(1, 3), R(1, 5)}, {PREV, R(1, 6)},     /* inclination_period_us, estimator_period_us */
    {R(1, 0), R(1, 6)}};                     /* dt_max_us */
/* the 19 are one run of uint32 (no padding) */
typedef char imuq_settings_run_check[offsetof(imuq_ahrs_settings_t, dt_max_us) -
                                     offsetof(imuq_ahrs_settings_t, tau_acc_us) == 4 * (N_RANGES - 1) ? 1 : -1];

static uint32_t range_end(unsigned char c, uint32_t prev)
{
    uint32_t v = c >> 4;
    unsigned e = c & 15u;
    if (c == PREV) return prev;
    while (e-- > 0) v *= 10u;
    return v;
}

void imuq_ahrs_settings_clamp(imuq_ahrs_settings_t *s)
{
    unsigned char *base = (unsigned char *)s + offsetof(imuq_ahrs_settings_t, tau_acc_us);
    uint32_t prev = 0;
    int i;
    if ((unsigned)s->gyro_range > (unsigned)IMUQ_GYRO_2000DPS) s->gyro_range = IMUQ_GYRO_2000DPS;
    if ((unsigned)s->accel_range > (unsigned)IMUQ_ACCEL_16G) s->accel_range = IMUQ_ACCEL_16G;
    for (i = 0; i < N_RANGES; i++) {
        uint32_t *v = (uint32_t *)(void *)(base + 4 * i);
        *v = clampu(*v, range_end(RANGE[i][0], prev), range_end(RANGE[i][1], prev));
        prev = *v;
    }
}

void imuq_ahrs_core_reset(imuq_ahrs_core_t *c, const imuq_ahrs_settings_t *s)
{
    uint32_t n;
    c->dt_max_us = s->dt_max_us;
    c->rest_time_us = s->rest_time_us;
    c->recovery_us = s->recovery_us;
    c->sub_us = s->inclination_period_us;
    c->est_us = s->estimator_period_us;
    c->gyro_range = (uint8_t)s->gyro_range;
    c->accel_range = (uint8_t)s->accel_range;
    c->flags = 0;
    c->rest_time = 0;
    c->startup_left = s->tau_acc_us; /* counted down from the initialisation on */
    c->recovery_left = 0;
    c->sub_time = 0; c->sub_n = c->sub_na = 0; c->sub_flags = 0;
    c->est_time = c->est_n = 0;
    c->cal_n = 0;
    c->rest_seed = 0;
    c->avg_n = 0;
    c->lin_n = 0;
    c->incl_pend = c->incl_last = c->est_stage = c->pend_na = 0;
    c->pend_fl = c->pend_est_fl = 0;
    c->pend_sub_time = c->pend_est_time = 0;
    c->pend_est_n = 0;
    n = s->tau_rest_us / s->inclination_period_us;
    c->avg_blocks = (uint16_t)(n < 1u ? 1u : (n > 65535u ? 65535u : n));
}

uint32_t imuq_ahrs_core_initialised(imuq_ahrs_core_t *c, uint32_t fl)
{
    c->rest_time = 0;
    c->sub_time = 0; c->sub_n = c->sub_na = 0; c->sub_flags = 0;
    c->est_time = c->est_n = 0;
    c->avg_n = 0;
    c->lin_n = 0;
    c->incl_pend = c->est_stage = 0;
    return fl | IMUQ_AHRS_FLAG_INITIALISED | IMUQ_AHRS_FLAG_STARTUP;
}

uint32_t imuq_ahrs_core_average(imuq_ahrs_core_t *c)
{
    if (c->avg_n >= c->avg_blocks) return 0;
    c->avg_n++;
    return c->avg_n;
}

uint32_t imuq_ahrs_core_lin_n(imuq_ahrs_core_t *c)
{
    if (c->lin_n < 65535u) c->lin_n++;
    return c->lin_n;
}

uint32_t imuq_ahrs_core_rest(imuq_ahrs_core_t *c, uint32_t fl, int still, uint32_t block_us)
{
    c->rest_time = still && c->rest_time_us != 0 ? fx_add_sat32(c->rest_time, block_us) : 0u;
    fl &= ~IMUQ_AHRS_FLAG_AT_REST;
    if (c->rest_time != 0 && c->rest_time >= c->rest_time_us) fl |= IMUQ_AHRS_FLAG_AT_REST;
    return fl;
}

uint32_t imuq_ahrs_core_saturated(imuq_ahrs_core_t *c, uint32_t fl)
{
    c->recovery_left = c->recovery_us;
    return fl | IMUQ_AHRS_FLAG_GYRO_SATURATED | (c->recovery_us != 0 ? IMUQ_AHRS_FLAG_RECOVERING : 0u);
}

void imuq_ahrs_core_latch(imuq_ahrs_core_t *c, int end, uint32_t bfl)
{
    c->pend_sub_time = c->sub_time;
    c->pend_na = c->sub_na;
    c->pend_fl = (uint16_t)(bfl & 0xFFFFu);
    c->incl_pend = c->sub_na > 0 ? 1u : 0u;
    c->incl_last = (end & IMUQ_AHRS_END_EST) != 0;
    if (end & IMUQ_AHRS_END_EST) {
        c->pend_est_time = c->est_time;
        c->pend_est_n = c->est_n;
        c->pend_est_fl = (uint16_t)(bfl & 0xFFFFu);
        c->est_stage = 1;
    }
}

int imuq_ahrs_core_est_step(imuq_ahrs_core_t *c, int *idx)
{
    int st = c->est_stage, nm;
    uint32_t efl = c->pend_est_fl;
    *idx = 0;
    if (st == 0) return IMUQ_AHRS_STEP_NONE;
    nm = (efl & (IMUQ_AHRS_FLAG_RECOVERING | IMUQ_AHRS_FLAG_GYRO_SATURATED)) ? 0 : (efl & IMUQ_AHRS_FLAG_AT_REST) ? 3 : 2;
    c->est_stage++;
    if (st <= 4) { *idx = (st - 1) >> 1; return (st & 1) ? IMUQ_AHRS_STEP_ROW_BIAS : IMUQ_AHRS_STEP_ROW_SCALE; }
    if (st == 5) return IMUQ_AHRS_STEP_PREPARE;
    st -= 6;
    if (st < 4 * nm) { *idx = st / 4; return IMUQ_AHRS_STEP_PH_BIAS + st % 4; }
    st -= 4 * nm;
    if (st == 0) return IMUQ_AHRS_STEP_FINISH;
    if (st == 1) return IMUQ_AHRS_STEP_ADAPT_TILT;
    c->est_stage = 0;
    return IMUQ_AHRS_STEP_ADAPT_RATE;
}

void imuq_ahrs_core_sub_done(imuq_ahrs_core_t *c) { c->sub_time = 0; c->sub_n = c->sub_na = 0; c->sub_flags = 0; }
void imuq_ahrs_core_est_done(imuq_ahrs_core_t *c) { c->est_time = c->est_n = 0; }

uint32_t imuq_ahrs_core_end(imuq_ahrs_core_t *c, uint32_t fl, uint32_t dt_us, int saturated)
{
    return imuq_ahrs_core_end_inline(c, fl, dt_us, saturated);
}

void imuq_ahrs_core_cal_start(imuq_ahrs_core_t *c)
{
    c->cal_n = 0;
    c->flags |= IMUQ_AHRS_FLAG_CALIBRATING;
    c->rest_seed = 1;
}

int32_t imuq_ahrs_core_cal_finish(imuq_ahrs_core_t *c)
{
    if (!(c->flags & IMUQ_AHRS_FLAG_CALIBRATING)) return IMUQ_AHRS_CAL_NOT_STARTED;
    c->flags &= ~IMUQ_AHRS_FLAG_CALIBRATING;
    if (c->cal_n < IMUQ_AHRS_CAL_MIN_SAMPLES) return IMUQ_AHRS_CAL_TOO_FEW;
    return (int32_t)c->cal_n;
}
