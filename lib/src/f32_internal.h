/* Private helpers of the float path. */
#ifndef IMUQ_F32_INTERNAL_H
#define IMUQ_F32_INTERNAL_H

#include <math.h>
#include "imuq/integrate_f32.h"

/* sqrtf(x) for the arguments the float path takes (x >= 0, finite, or a NaN it passes on): on a single-precision
 * FPU (Cortex-M4F/M7/M33) the instruction itself, VSQRT.F32 (IEEE 754, correctly rounded: libm's sqrtf is that
 * instruction too, behind an errno wrapper that -ffreestanding turns into a call per root); elsewhere sqrtf. */
#if defined(__GNUC__) && defined(__ARM_FP) && (__ARM_FP & 4) && !defined(__SOFTFP__)
static inline float imuq_sqrtf(float x)
{
    float r;
    __asm__("vsqrt.f32 %0, %1" : "=t"(r) : "t"(x));
    return r;
}
#define IMUQ_SQRTF imuq_sqrtf
#else
#define IMUQ_SQRTF sqrtf
#endif

/* 1 where floating point is done in software (AVR, Cortex-M0, any ARM soft-float build): code size over
 * written-out sums there */
#if defined(__AVR__) || defined(__SOFTFP__)
#define IMUQ_F32_SOFT 1
#else
#define IMUQ_F32_SOFT 0
#endif

/* fabsf: the builtin is one VABS (or a bit clear); -ffreestanding (-fno-builtin) would make it a libm call */
#if defined(__GNUC__)
#define IMUQ_FABSF __builtin_fabsf
#else
#define IMUQ_FABSF fabsf
#endif

/* Kahan step: *sum += inc with compensation *c. */
static inline float imuq_kahan_f32(float sum, float inc, float *c)
{
    float y = inc - *c;
    float t = sum + y;
    *c = (t - sum) - y;
    return t;
}

/* One integration step (imuq_integrate_step_f32's, dt_us <= IMUQ_INTEGRATE_F32_MAX_STEP_US): here, so that the
 * filter's strapdown has it in line. */
static inline void imuq_integrate_once_f32(imuq_integrate_f32_t *s, float rx, float ry, float rz, uint32_t dt_us)
{
    float half_dt = (float)dt_us * 0.5e-6f;
    float hx = rx * half_dt, hy = ry * half_dt, hz = rz * half_dt;
    float h2 = hx * hx + hy * hy + hz * hz;
    float k = 1.0f + h2 * (1.0f / 3.0f + h2 * (2.0f / 15.0f + h2 * (17.0f / 315.0f)));
    float tx = hx * k, ty = hy * k, tz = hz * k;
    imuq_quat_f32_t q = s->q;
    float dw = -(q.x * tx + q.y * ty + q.z * tz);
    float dx = q.w * tx + q.y * tz - q.z * ty;
    float dy = q.w * ty - q.x * tz + q.z * tx;
    float dz = q.w * tz + q.x * ty - q.y * tx;
    float r;
    q.w = imuq_kahan_f32(q.w, dw, &s->c[0]);
    q.x = imuq_kahan_f32(q.x, dx, &s->c[1]);
    q.y = imuq_kahan_f32(q.y, dy, &s->c[2]);
    q.z = imuq_kahan_f32(q.z, dz, &s->c[3]);
    /* exact renormalisation by 1/|q|; the compensation terms scale with it */
    r = 1.0f / IMUQ_SQRTF(q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z);
    s->q.w = q.w * r; s->q.x = q.x * r; s->q.y = q.y * r; s->q.z = q.z * r;
    s->c[0] *= r; s->c[1] *= r; s->c[2] *= r; s->c[3] *= r;
}

#endif
