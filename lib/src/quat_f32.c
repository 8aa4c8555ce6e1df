/* Quaternion algebra and rotations in single-precision float (the float twin of quat_q16.c). */
#include "imuq/quat_f32.h"

#include <math.h>
#include "f32_internal.h"

#define IMUQ_PI_F 3.14159265358979f

static imuq_quat_f32_t mk(float w, float x, float y, float z)
{
    imuq_quat_f32_t q;
    q.w = w; q.x = x; q.y = y; q.z = z;
    return q;
}

imuq_quat_f32_t imuq_quat_identity_f32(void) { return mk(1.0f, 0.0f, 0.0f, 0.0f); }
imuq_quat_f32_t imuq_quat_add_f32(imuq_quat_f32_t a, imuq_quat_f32_t b) { return mk(a.w + b.w, a.x + b.x, a.y + b.y, a.z + b.z); }
imuq_quat_f32_t imuq_quat_sub_f32(imuq_quat_f32_t a, imuq_quat_f32_t b) { return mk(a.w - b.w, a.x - b.x, a.y - b.y, a.z - b.z); }
imuq_quat_f32_t imuq_quat_neg_f32(imuq_quat_f32_t q) { return mk(-q.w, -q.x, -q.y, -q.z); }
imuq_quat_f32_t imuq_quat_scale_f32(imuq_quat_f32_t q, float s) { return mk(q.w * s, q.x * s, q.y * s, q.z * s); }
imuq_quat_f32_t imuq_quat_conj_f32(imuq_quat_f32_t q) { return mk(q.w, -q.x, -q.y, -q.z); }

imuq_quat_f32_t imuq_quat_mul_f32(imuq_quat_f32_t a, imuq_quat_f32_t b)
{
    return mk(a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z,
              a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
              a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x,
              a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w);
}

float imuq_quat_dot_f32(imuq_quat_f32_t a, imuq_quat_f32_t b) { return a.w * b.w + a.x * b.x + a.y * b.y + a.z * b.z; }
float imuq_quat_norm_f32(imuq_quat_f32_t q) { return IMUQ_SQRTF(imuq_quat_dot_f32(q, q)); }

imuq_quat_f32_t imuq_quat_normalize_f32(imuq_quat_f32_t q)
{
    const float n2 = imuq_quat_dot_f32(q, q);
    if (n2 > 1e-30f && n2 < 1e30f) return imuq_quat_scale_f32(q, 1.0f / IMUQ_SQRTF(n2));
    /* tiny (squares underflow) or huge (squares overflow): rescale by the largest component first */
    float m = IMUQ_FABSF(q.w);
    if (IMUQ_FABSF(q.x) > m) m = IMUQ_FABSF(q.x);
    if (IMUQ_FABSF(q.y) > m) m = IMUQ_FABSF(q.y);
    if (IMUQ_FABSF(q.z) > m) m = IMUQ_FABSF(q.z);
    if (m == 0.0f) return imuq_quat_identity_f32();
    if (!(m <= 3.4e38f)) return mk(NAN, NAN, NAN, NAN); /* NaN or Inf input */
    {
        /* not * (1/m): 1/m overflows for subnormals; then r / |r| (scalars: no quaternion temporaries in the frame) */
        const float w = q.w / m, x = q.x / m, y = q.y / m, z = q.z / m;
        const float sc = 1.0f / IMUQ_SQRTF(w * w + x * x + y * y + z * z);
        return mk(w * sc, x * sc, y * sc, z * sc);
    }
}

imuq_quat_f32_t imuq_quat_inverse_f32(imuq_quat_f32_t q)
{
    const float n2 = imuq_quat_dot_f32(q, q);
    if (n2 == 0.0f) return mk(0.0f, 0.0f, 0.0f, 0.0f);
    return imuq_quat_scale_f32(imuq_quat_conj_f32(q), 1.0f / n2);
}

imuq_quat_f32_t imuq_quat_div_f32(imuq_quat_f32_t a, imuq_quat_f32_t b)
{
    const float n2 = imuq_quat_dot_f32(b, b);
    if (n2 == 0.0f) return mk(0.0f, 0.0f, 0.0f, 0.0f);
    const imuq_quat_f32_t p = imuq_quat_mul_f32(a, imuq_quat_conj_f32(b));
    return mk(p.w / n2, p.x / n2, p.y / n2, p.z / n2);
}

static imuq_vec3_f32_t mkv(float x, float y, float z)
{
    imuq_vec3_f32_t v;
    v.x = x; v.y = y; v.z = z;
    return v;
}

imuq_vec3_f32_t imuq_quat_rotate_f32(imuq_quat_f32_t q, imuq_vec3_f32_t v)
{
    /* v' = (w^2 - u.u) v + 2 (u.v) u + 2 w (u x v) */
    const float A = q.w * q.w - (q.x * q.x + q.y * q.y + q.z * q.z);
    const float B = 2.0f * (q.x * v.x + q.y * v.y + q.z * v.z);
    const float cx = 2.0f * (q.y * v.z - q.z * v.y), cy = 2.0f * (q.z * v.x - q.x * v.z);
    const float cz = 2.0f * (q.x * v.y - q.y * v.x);
    return mkv(A * v.x + B * q.x + q.w * cx, A * v.y + B * q.y + q.w * cy, A * v.z + B * q.z + q.w * cz);
}

imuq_mat3_f32_t imuq_quat_to_matrix_f32(imuq_quat_f32_t q)
{
    imuq_mat3_f32_t r;
    const float w = q.w, x = q.x, y = q.y, z = q.z;
    r.m[0] = w * w + x * x - y * y - z * z; r.m[1] = 2.0f * (x * y - w * z); r.m[2] = 2.0f * (x * z + w * y);
    r.m[3] = 2.0f * (x * y + w * z); r.m[4] = w * w - x * x + y * y - z * z; r.m[5] = 2.0f * (y * z - w * x);
    r.m[6] = 2.0f * (x * z - w * y); r.m[7] = 2.0f * (y * z + w * x); r.m[8] = w * w - x * x - y * y + z * z;
    return r;
}

imuq_quat_f32_t imuq_quat_from_axis_angle_f32(imuq_vec3_f32_t axis, float angle)
{
    const float s = sinf(0.5f * angle), c = cosf(0.5f * angle);
    return mk(c, s * axis.x, s * axis.y, s * axis.z);
}

imuq_quat_f32_t imuq_quat_from_euler_f32(imuq_vec3_f32_t e)
{
    const float sr = sinf(0.5f * e.x), cr = cosf(0.5f * e.x);
    const float sp = sinf(0.5f * e.y), cp = cosf(0.5f * e.y);
    const float sy = sinf(0.5f * e.z), cy = cosf(0.5f * e.z);
    return mk(cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy,
              cr * cp * sy - sr * sp * cy);
}

imuq_vec3_f32_t imuq_quat_to_euler_f32(imuq_quat_f32_t q)
{
    const float w = q.w, x = q.x, y = q.y, z = q.z;
    const float ra = 2.0f * (w * x + y * z), rb = w * w - x * x - y * y + z * z;
    const float ya = 2.0f * (w * z + x * y), yb = w * w + x * x - y * y - z * z;
    const float sp = 2.0f * (w * y - x * z), n2 = w * w + x * x + y * y + z * z;
    const float hyp = IMUQ_SQRTF(ra * ra + rb * rb); /* cos(pitch) |q|^2 */
    imuq_vec3_f32_t e;
    e.y = atan2f(sp, hyp);
    if (hyp < n2 * 2.44140625e-4f) { /* gimbal lock (cos pitch < 2^-12): roll := 0, yaw = 2 atan2(z, w) */
        float yaw = 2.0f * atan2f(z, w);
        if (yaw > IMUQ_PI_F) yaw -= 2.0f * IMUQ_PI_F;
        if (yaw < -IMUQ_PI_F) yaw += 2.0f * IMUQ_PI_F;
        e.x = 0.0f;
        e.z = yaw;
        return e;
    }
    e.x = atan2f(ra, rb);
    e.z = atan2f(ya, yb);
    return e;
}

imuq_quat_f32_t imuq_quat_slerp_f32(imuq_quat_f32_t a, imuq_quat_f32_t b, float t)
{
    if (t < 0.0f) t = 0.0f;
    if (t > 1.0f) t = 1.0f;
    float d = imuq_quat_dot_f32(a, b);
    if (d < 0.0f) { b = imuq_quat_neg_f32(b); d = -d; }
    if (d > 0.9995f) /* nearly parallel: normalised linear interpolation */
        return imuq_quat_normalize_f32(imuq_quat_add_f32(a, imuq_quat_scale_f32(imuq_quat_sub_f32(b, a), t)));
    const float theta = acosf(d), s = sinf(theta);
    const float k0 = sinf((1.0f - t) * theta) / s, k1 = sinf(t * theta) / s;
    return imuq_quat_add_f32(imuq_quat_scale_f32(a, k0), imuq_quat_scale_f32(b, k1));
}
