/* Magnetometer units and calibration, float path (imuq/magcal.h). */
#include "imuq/magcal.h"

void imuq_magcal_identity_f32(imuq_magcal_f32_t *c)
{
    int i;
    for (i = 0; i < 3; i++) c->offset[i] = 0.0f;
    for (i = 0; i < 9; i++) c->matrix[i] = (i % 4 == 0) ? 1.0f : 0.0f;
}

imuq_vec3_f32_t imuq_magcal_apply_f32(const imuq_magcal_f32_t *c, imuq_vec3_f32_t m_ut)
{
    const float d[3] = {m_ut.x - c->offset[0], m_ut.y - c->offset[1], m_ut.z - c->offset[2]};
    const float *M = c->matrix;
    imuq_vec3_f32_t r;
    r.x = M[0] * d[0] + M[1] * d[1] + M[2] * d[2];
    r.y = M[3] * d[0] + M[4] * d[1] + M[5] * d[2];
    r.z = M[6] * d[0] + M[7] * d[1] + M[8] * d[2];
    return r;
}

imuq_vec3_f32_t imuq_mag_counts_to_ut_f32(const int16_t counts[3], uint32_t num, uint32_t den)
{
    const float k = den ? (float)num / (float)den : 0.0f;
    imuq_vec3_f32_t r;
    r.x = (float)counts[0] * k;
    r.y = (float)counts[1] * k;
    r.z = (float)counts[2] * k;
    return r;
}

size_t imuq_magcal_run_f32(const imuq_magcal_f32_t *c, const int16_t *counts, size_t n, uint32_t num, uint32_t den,
                           float *out_ut)
{
    for (size_t i = 0; i < n; i++) {
        imuq_vec3_f32_t m = imuq_mag_counts_to_ut_f32(&counts[3 * i], num, den);
        if (c) m = imuq_magcal_apply_f32(c, m);
        out_ut[3 * i] = m.x; out_ut[3 * i + 1] = m.y; out_ut[3 * i + 2] = m.z;
    }
    return n;
}
