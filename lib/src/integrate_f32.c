/* Gyro integration, float path: exact constant-rate rotation per step with compensated summation. */
#include "imuq/integrate_f32.h"
#include <math.h>
#include "f32_internal.h"

void imuq_integrate_init_f32(imuq_integrate_f32_t *s, imuq_quat_f32_t q0)
{
    float n2 = q0.w * q0.w + q0.x * q0.x + q0.y * q0.y + q0.z * q0.z;
    int i;
    if (!(n2 > 0.0f) || !isfinite(n2)) {
        q0.w = 1.0f; q0.x = 0.0f; q0.y = 0.0f; q0.z = 0.0f;
    } else {
        float r = 1.0f / IMUQ_SQRTF(n2);
        q0.w *= r; q0.x *= r; q0.y *= r; q0.z *= r;
    }
    s->q = q0;
    for (i = 0; i < 4; i++) s->c[i] = 0.0f;
}

uint32_t imuq_integrate_step_f32(imuq_integrate_f32_t *s, imuq_vec3_f32_t rate, uint32_t dt_us)
{
    uint32_t left;
    /* finite: x - x is 0 for a finite x, NaN for an infinity or a NaN (one test for the three, rate kept in its
     * registers) */
    if (!((rate.x - rate.x) + (rate.y - rate.y) + (rate.z - rate.z) == 0.0f) || dt_us == 0) return 0;
    if (dt_us > IMUQ_INTEGRATE_F32_MAX_DT_US) dt_us = IMUQ_INTEGRATE_F32_MAX_DT_US;
    for (left = dt_us; left > IMUQ_INTEGRATE_F32_MAX_STEP_US; left -= IMUQ_INTEGRATE_F32_MAX_STEP_US)
        imuq_integrate_once_f32(s, rate.x, rate.y, rate.z, IMUQ_INTEGRATE_F32_MAX_STEP_US);
    imuq_integrate_once_f32(s, rate.x, rate.y, rate.z, left); /* 0 < left <= the step */
    return dt_us;
}

imuq_quat_f32_t imuq_integrate_get_f32(const imuq_integrate_f32_t *s) { return s->q; }

size_t imuq_integrate_run_f32(imuq_integrate_f32_t *s, const float *rate, const uint32_t *dt_us, size_t n, float *out)
{
    size_t i;
    for (i = 0; i < n; i++) {
        imuq_vec3_f32_t r;
        r.x = rate[3 * i]; r.y = rate[3 * i + 1]; r.z = rate[3 * i + 2];
        imuq_integrate_step_f32(s, r, dt_us[i]);
        if (out != NULL) {
            out[4 * i] = s->q.w; out[4 * i + 1] = s->q.x; out[4 * i + 2] = s->q.y; out[4 * i + 3] = s->q.z;
        }
    }
    return n;
}

size_t imuq_integrate_state_size_f32(void) { return sizeof(imuq_integrate_f32_t); }
