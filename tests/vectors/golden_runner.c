/* Golden-vector replay: runs every case of golden.c through the Q16 library (integer only, no stdio). */
#include "golden_runner.h"

#include "imuq/imuq.h"

typedef union { float f; int32_t i; } bits_t;

static unsigned run_case(const golden_case_t *c, int32_t out[9])
{
    const int32_t *a = c->in;
    imuq_quat_q16_t p, q;
    imuq_vec3_q16_t v;
    p.w = a[0]; p.x = a[1]; p.y = a[2]; p.z = a[3];
    q.w = a[4]; q.x = a[5]; q.y = a[6]; q.z = a[7];
    v.x = a[4]; v.y = a[5]; v.z = a[6];
    switch ((enum golden_op)c->op) {
    case G_Q16_MUL: out[0] = imuq_mul_q16(a[0], a[1]); return 1;
    case G_Q16_DIV: out[0] = imuq_div_q16(a[0], a[1]); return 1;
    case G_Q16_SQRT: out[0] = imuq_sqrt_q16(a[0]); return 1;
    case G_Q16_ADD: out[0] = imuq_add_q16(a[0], a[1]); return 1;
    case G_Q16_SUB: out[0] = imuq_sub_q16(a[0], a[1]); return 1;
    case G_Q16_FROM_INT: out[0] = imuq_int_to_q16(a[0]); return 1;
    case G_Q16_FROM_FLOAT: { bits_t b; b.i = a[0]; out[0] = imuq_f32_to_q16(b.f); return 1; }
    case G_Q16_TO_FLOAT: { bits_t b; b.f = imuq_q16_to_f32(a[0]); out[0] = b.i; return 1; }
    case G_Q16_SIN: out[0] = imuq_sin_q16(a[0]); return 1;
    case G_Q16_COS: out[0] = imuq_cos_q16(a[0]); return 1;
    case G_Q16_ATAN2: out[0] = imuq_atan2_q16(a[0], a[1]); return 1;
    case G_Q16_ASIN: out[0] = imuq_asin_q16(a[0]); return 1;
    case G_QUAT_MUL: p = imuq_quat_mul_q16(p, q); break;
    case G_QUAT_DOT: out[0] = imuq_quat_dot_q16(p, q); return 1;
    case G_QUAT_NORM: out[0] = imuq_quat_norm_q16(p); return 1;
    case G_QUAT_SCALE: p = imuq_quat_scale_q16(p, a[4]); break;
    case G_QUAT_ROTATE: v = imuq_quat_rotate_q16(p, v); out[0] = v.x; out[1] = v.y; out[2] = v.z; return 3;
    case G_QUAT_MATRIX: {
        const imuq_mat3_q16_t m = imuq_quat_to_matrix_q16(p);
        for (unsigned i = 0; i < 9; i++) out[i] = m.m[i];
        return 9;
    }
    case G_QUAT_NORMALIZE: p = imuq_quat_normalize_q16(p); break;
    case G_QUAT_INVERSE: p = imuq_quat_inverse_q16(p); break;
    case G_QUAT_DIV: p = imuq_quat_div_q16(p, q); break;
    case G_QUAT_AXIS_ANGLE: v.x = a[0]; v.y = a[1]; v.z = a[2]; p = imuq_quat_from_axis_angle_q16(v, a[3]); break;
    case G_MAG_COUNTS_TO_UT: {
        const int16_t cnt[3] = {(int16_t)a[0], (int16_t)a[1], (int16_t)a[2]};
        v = imuq_mag_counts_to_ut_q16(cnt, (uint32_t)a[3], (uint32_t)a[4]);
        out[0] = v.x; out[1] = v.y; out[2] = v.z;
        return 3;
    }
    case G_MAGCAL_APPLY: {
        imuq_magcal_q16_t cal;
        const int32_t nb = a[7] == INT32_MIN ? INT32_MAX : -a[7];
        cal.offset[0] = a[3]; cal.offset[1] = a[4]; cal.offset[2] = a[5];
        cal.matrix[0] = a[6]; cal.matrix[1] = a[7]; cal.matrix[2] = nb;
        cal.matrix[3] = a[7]; cal.matrix[4] = a[6]; cal.matrix[5] = a[7];
        cal.matrix[6] = nb; cal.matrix[7] = a[7]; cal.matrix[8] = a[6];
        v.x = a[0]; v.y = a[1]; v.z = a[2];
        v = imuq_magcal_apply_q16(&cal, v);
        out[0] = v.x; out[1] = v.y; out[2] = v.z;
        return 3;
    }
    default: return 0;
    }
    out[0] = p.w; out[1] = p.x; out[2] = p.y; out[3] = p.z;
    return 4;
}

static uint32_t absdiff(int32_t x, int32_t y)
{
    return x > y ? (uint32_t)x - (uint32_t)y : (uint32_t)y - (uint32_t)x;
}

unsigned golden_run_all(void)
{
    unsigned bad = 0;
    for (unsigned k = 0; k < golden_case_count; k++) {
        const golden_case_t *c = &golden_cases[k];
        int32_t out[9];
        const unsigned n = run_case(c, out);
        if (n != c->n_out) { bad++; continue; }
        for (unsigned i = 0; i < n; i++) {
            if (absdiff(out[i], c->out[i]) > c->tol) { bad++; break; }
        }
    }
    return bad;
}

uint32_t golden_digest(void)
{
    uint32_t h = 2166136261u;
    for (unsigned k = 0; k < golden_case_count; k++) {
        int32_t out[9];
        const unsigned n = run_case(&golden_cases[k], out);
        for (unsigned i = 0; i < n; i++) {
            uint32_t u = (uint32_t)out[i];
            for (unsigned b = 0; b < 4; b++) { h ^= (u >> (8u * b)) & 0xFFu; h *= 16777619u; }
        }
    }
    return h;
}
