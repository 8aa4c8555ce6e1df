/* Magnetometer units and calibration, integer path (imuq/magcal.h). */
#include "imuq/magcal.h"
#include "fixed.h"

void imuq_magcal_identity_q16(imuq_magcal_q16_t *c)
{
    int i;
    for (i = 0; i < 3; i++) c->offset[i] = 0;
    for (i = 0; i < 9; i++) c->matrix[i] = (i % 4 == 0) ? 65536 : 0;
}

/* round(|m| / 2^16) with the sign of m, ties away from zero, saturated to int32 (|m| < 2^64) */
static int32_t round16_sat(uint64_t mag, int neg)
{
    const uint64_t r = (mag >> 16) + ((mag >> 15) & 1u);
    if (r > (uint64_t)INT32_MAX) return neg ? INT32_MIN : INT32_MAX;
    return neg ? -(int32_t)r : (int32_t)r;
}

imuq_vec3_q16_t imuq_magcal_apply_q16(const imuq_magcal_q16_t *c, imuq_vec3_q16_t m_ut)
{
    const int32_t v[3] = {m_ut.x, m_ut.y, m_ut.z};
    int32_t d[3], r[3];
    int i, j;
    for (i = 0; i < 3; i++) d[i] = fx_sat32((int64_t)v[i] - c->offset[i]);
    for (i = 0; i < 3; i++) {
        /* the three products of a row, exact, as sign and magnitude (each < 2^62: no overflow in the sum's
         * magnitude, up to 3 x 2^62 < 2^64, kept as an unsigned difference of the positive and negative parts) */
        uint64_t pos = 0u, neg = 0u;
        for (j = 0; j < 3; j++) {
            int n;
            const uint64_t p = fx_smag64(c->matrix[3 * i + j], d[j], &n);
            if (n) neg += p; else pos += p;
        }
        r[i] = round16_sat(pos >= neg ? pos - neg : neg - pos, pos < neg);
    }
    {
        imuq_vec3_q16_t out;
        out.x = r[0]; out.y = r[1]; out.z = r[2];
        return out;
    }
}

imuq_vec3_q16_t imuq_mag_counts_to_ut_q16(const int16_t counts[3], uint32_t num, uint32_t den)
{
    int32_t r[3] = {0, 0, 0};
    int i;
    for (i = 0; i < 3 && den != 0u; i++) {
        /* |counts| num 2^16 < 2^15 2^32 2^16 = 2^63: exact; rounded to nearest, ties away from zero */
        const uint64_t m = fx_umul64(fx_uabs(counts[i]), num) << 16;
        const uint64_t q = (m + den / 2u) / den;
        r[i] = q > (uint64_t)INT32_MAX ? (counts[i] < 0 ? INT32_MIN : INT32_MAX)
                                       : (counts[i] < 0 ? -(int32_t)q : (int32_t)q);
    }
    {
        imuq_vec3_q16_t out;
        out.x = r[0]; out.y = r[1]; out.z = r[2];
        return out;
    }
}

size_t imuq_magcal_run_q16(const imuq_magcal_q16_t *c, const int16_t *counts, size_t n, uint32_t num, uint32_t den,
                           int32_t *out_ut)
{
    for (size_t i = 0; i < n; i++) {
        imuq_vec3_q16_t m = imuq_mag_counts_to_ut_q16(&counts[3 * i], num, den);
        if (c) m = imuq_magcal_apply_q16(c, m);
        out_ut[3 * i] = m.x; out_ut[3 * i + 1] = m.y; out_ut[3 * i + 2] = m.z;
    }
    return n;
}
