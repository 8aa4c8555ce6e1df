/* mpu6050_model: a register-level simulated MPU-6050 behind the I2C bus (QEMU boards), moved by a deterministic,
 * integer-only motion profile with a known truth. */
#include "mpu6050_model.h"

#include "../drivers/mpu6050_regs.h"
#include "imuq/sensor.h"

#define ONE_Q30 ((int32_t)1 << 30)
/* round(pi / 360e6 * 2^56): half-angle in rad of 1 mdps over 1 ms, in Q56. */
#define HALF_ANGLE_PER_MDPS_Q56 628829694u
#define TEMP_25C (-3920) /* (25 - 36.53) * 340 */

/* a * b / 2^30, rounded half away from zero (sign-magnitude: no shift of a negative value). */
static int32_t mulq30(int32_t a, int32_t b)
{
    int64_t p = (int64_t)a * b;
    uint64_t mag = p < 0 ? (uint64_t)0 - (uint64_t)p : (uint64_t)p;
    mag = (mag + (1u << 29)) >> 30;
    return p < 0 ? -(int32_t)mag : (int32_t)mag;
}

/* v / 2^sh rounded half away from zero, 0 < sh < 31. */
static int32_t shr_round(int32_t v, unsigned sh)
{
    uint32_t mag = v < 0 ? 0u - (uint32_t)v : (uint32_t)v;
    mag = (mag + (1u << (sh - 1u))) >> sh;
    return v < 0 ? -(int32_t)mag : (int32_t)mag;
}

#if defined(__GNUC__)
__attribute__((noinline)) /* out of line (flash: six uses) */
#endif
static int16_t sat16(int32_t v)
{
    return (int16_t)(v > 32767 ? 32767 : (v < -32768 ? -32768 : v));
}

static void load_segment(mpu6050_model_t *m)
{
    const sim_segment_t *s = &m->profile->segments[m->seg];
    int32_t h[3];
    for (unsigned i = 0; i < 3u; i++) {
        int32_t r = s->rate_mdps[i];
        uint64_t mag = (uint64_t)(r < 0 ? 0u - (uint32_t)r : (uint32_t)r) * HALF_ANGLE_PER_MDPS_Q56;
        mag = (mag + (1u << 25)) >> 26;
        h[i] = r < 0 ? -(int32_t)mag : (int32_t)mag;
    }
    /* dq = (cos eta, sin(eta)/eta * h), eta = |h| <= 0.0175: series to eta^4 (next terms < 2^-40). e2, e4 >= 0:
     * unsigned divisions (the same quotients; no signed division helper linked) */
    uint32_t e2 = (uint32_t)(mulq30(h[0], h[0]) + mulq30(h[1], h[1]) + mulq30(h[2], h[2]));
    uint32_t e4 = (uint32_t)mulq30((int32_t)e2, (int32_t)e2);
    m->dq[0] = ONE_Q30 - (int32_t)(e2 / 2u) + (int32_t)(e4 / 24u);
    int32_t s_ = ONE_Q30 - (int32_t)(e2 / 6u) + (int32_t)(e4 / 120u);
    for (unsigned i = 0; i < 3u; i++) {
        m->dq[1 + i] = mulq30(h[i], s_);
    }
    m->seg_left_ms = s->dur_ms;
}

static void reset_regs(mpu6050_model_t *m)
{
    for (unsigned i = 0; i < sizeof m->regs; i++) {
        m->regs[i] = 0;
    }
    m->regs[MPU6050_REG_PWR_MGMT_1] = MPU6050_PWR1_SLEEP;
    m->regs[MPU6050_REG_WHO_AM_I] = m->who_am_i;
    m->sample_wait_ms = 1;
}

void mpu6050_model_init(mpu6050_model_t *m, const sim_profile_t *profile, uint8_t who_am_i, uint32_t startup_ms)
{
    m->startup_ms = startup_ms;
    m->awake_ms = 0;
    m->profile = profile;
    for (unsigned i = 0; i < 4u; i++) {
        m->q[i] = profile->q0[i];
    }
    m->seg = 0;
    m->rate_seg = 0;
    m->rate_sum[0] = m->rate_sum[1] = m->rate_sum[2] = 0;
    m->rate_n = 0;
    m->steps = 0;
    m->lcg = profile->seed;
    m->ptr = 0;
    m->who_am_i = who_am_i;
    for (unsigned i = 0; i < 3u; i++) {
        m->mount[i] = (int8_t)(i + 1u);
    }
    load_segment(m);
    reset_regs(m);
}

bool mpu6050_model_mount(mpu6050_model_t *m, const int8_t axes[3])
{
    unsigned seen = 0;
    for (unsigned i = 0; i < 3u; i++) {
        int a = axes[i] < 0 ? -axes[i] : axes[i];
        if (a < 1 || a > 3 || (seen & (1u << a)) != 0u) {
            return false;
        }
        seen |= 1u << a;
    }
    for (unsigned i = 0; i < 3u; i++) {
        m->mount[i] = axes[i];
    }
    return true;
}

bool mpu6050_model_ready(const mpu6050_model_t *m)
{
    return m->steps >= m->startup_ms;
}

static int32_t noise(mpu6050_model_t *m, uint16_t n)
{
    m->lcg = m->lcg * 1664525u + 1013904223u;
    uint32_t span = 2u * n + 1u;
    return (int32_t)((m->lcg >> 8) % span) - (int32_t)n;
}

static void put_be16(uint8_t *p, int16_t v)
{
    uint16_t u = (uint16_t)v;
    p[0] = (uint8_t)(u >> 8);
    p[1] = (uint8_t)(u & 0xFFu);
}

static void step_physics(mpu6050_model_t *m)
{
    /* r = q (x) dq: r[i] = sum over k, in this order, of sign x mulq30(q[ia], dq[ib]) (a table: flash) */
    static const int8_t T[4][4][3] = {{{0, 0, 1}, {1, 1, -1}, {2, 2, -1}, {3, 3, -1}},
                                      {{0, 1, 1}, {1, 0, 1}, {2, 3, 1}, {3, 2, -1}},
                                      {{0, 2, 1}, {1, 3, -1}, {2, 0, 1}, {3, 1, 1}},
                                      {{0, 3, 1}, {1, 2, 1}, {2, 1, -1}, {3, 0, 1}}};
    const int32_t *a = m->q, *b = m->dq;
    int32_t r[4];
    for (unsigned i = 0; i < 4u; i++) {
        int32_t acc = 0;
        for (unsigned k = 0; k < 4u; k++) {
            int32_t t = mulq30(a[T[i][k][0]], b[T[i][k][1]]);
            acc = T[i][k][2] > 0 ? acc + t : acc - t;
        }
        r[i] = acc;
    }
    m->steps++;
    m->rate_seg = m->seg;
    if (m->rate_n < 1024u) { /* a sample comes every 256 steps at most: never reached */
        for (unsigned i = 0; i < 3u; i++) {
            m->rate_sum[i] += m->profile->segments[m->seg].rate_mdps[i]; /* 1024 x 2e6 < 2^31 */
        }
        m->rate_n++;
    }
    if ((m->steps & 63u) == 0u) {
        /* first-order Newton step towards |q| = 1: q *= (3 - |q|^2) / 2 */
        int32_t n2 = mulq30(r[0], r[0]) + mulq30(r[1], r[1]) + mulq30(r[2], r[2]) + mulq30(r[3], r[3]);
        int32_t c = ONE_Q30 + (ONE_Q30 - n2) / 2;
        for (unsigned i = 0; i < 4u; i++) {
            r[i] = mulq30(r[i], c);
        }
    }
    for (unsigned i = 0; i < 4u; i++) {
        m->q[i] = r[i];
    }
    if (--m->seg_left_ms == 0u) {
        m->seg = (uint16_t)((m->seg + 1u) % m->profile->n_segments);
        load_segment(m);
    }
}

/* Gyro counts for rate + bias at FS_SEL fs with the datasheet sensitivity the library converts with
 * (imuq_gyro_lsb_per_dps_x10: 131, 65.5, 32.8, 16.4 LSB per deg/s): round(mdps * lsb_x10 / 10000), ties away from
 * zero (saturated by the caller). */
static int32_t gyro_counts(int32_t mdps, unsigned fs)
{
    uint32_t lsb_x10 = imuq_gyro_lsb_per_dps_x10((imuq_gyro_range_t)fs);
    uint32_t mag = mdps < 0 ? 0u - (uint32_t)mdps : (uint32_t)mdps;
    if (mag > 3000000u) {
        mag = 3000000u; /* far beyond any range: keeps the product inside 32 bits */
    }
    mag = (mag * lsb_x10 + 5000u) / 10000u;
    return mdps < 0 ? -(int32_t)mag : (int32_t)mag;
}

static void latch_sample(mpu6050_model_t *m)
{
    const int32_t *q = m->q;
    /* specific force at rest = gravity reaction, +z earth (ENU), seen in the body frame: R^T e_z (Q2.30 g) */
    int32_t g[3];
    g[0] = 2 * (mulq30(q[1], q[3]) - mulq30(q[0], q[2]));
    g[1] = 2 * (mulq30(q[2], q[3]) + mulq30(q[0], q[1]));
    g[2] = mulq30(q[0], q[0]) - mulq30(q[1], q[1]) - mulq30(q[2], q[2]) + mulq30(q[3], q[3]);
    unsigned afs = (m->regs[MPU6050_REG_ACCEL_CONFIG] >> 3) & 3u;
    unsigned fs = (m->regs[MPU6050_REG_GYRO_CONFIG] >> 3) & 3u;
    /* the rate reported is the mean of the steps since the last sample, rounded (ties away from zero): at 1 kHz
     * the one step just taken; at a lower rate what the gyro's low-pass passes, so that the rate times the sample
     * period is the angle turned, as with the real chip */
    const sim_segment_t *s = &m->profile->segments[m->rate_seg];
    int32_t rate[3];
    for (unsigned i = 0; i < 3u; i++) {
        const uint32_t n = m->rate_n; /* the mean as sign and magnitude: unsigned divisions */
        const int32_t v = m->rate_sum[i];
        const uint32_t mag = ((v >= 0 ? (uint32_t)v : 0u - (uint32_t)v) + n / 2u) / (n > 1u ? n : 1u);
        rate[i] = n <= 1u ? (n == 1u ? v : s->rate_mdps[i]) : (v >= 0 ? (int32_t)mag : -(int32_t)mag);
        m->rate_sum[i] = 0;
    }
    m->rate_n = 0;
    /* zero-rate output still settling after wake-up: MPU6050_MODEL_SETTLE_MDPS decaying linearly to 0 */
    int32_t settle = 0;
    if (m->awake_ms < MPU6050_MODEL_SETTLE_MS) {
        settle = (int32_t)((uint32_t)MPU6050_MODEL_SETTLE_MDPS * (MPU6050_MODEL_SETTLE_MS - m->awake_ms) /
                           MPU6050_MODEL_SETTLE_MS);
    }
    /* counts along the body axes (rounded, noised), then into the registers of the sensor axes they lie along */
    int32_t acc[3], gyr[3];
    for (unsigned i = 0; i < 3u; i++) {
        acc[i] = shr_round(g[i], 16u + afs) + noise(m, m->profile->accel_noise);
    }
    for (unsigned i = 0; i < 3u; i++) {
        gyr[i] = gyro_counts(rate[i] + m->profile->gyro_bias_mdps[i] + settle, fs) +
                 noise(m, m->profile->gyro_noise);
    }
    uint8_t *d = &m->regs[MPU6050_REG_ACCEL_XOUT_H];
    for (unsigned i = 0; i < 3u; i++) {
        int a = m->mount[i];
        unsigned j = (unsigned)(a < 0 ? -a : a) - 1u;
        put_be16(d + 2u * j, sat16(a < 0 ? -acc[i] : acc[i]));
        put_be16(d + 8u + 2u * j, sat16(a < 0 ? -gyr[i] : gyr[i]));
    }
    put_be16(d + 6, TEMP_25C);
    m->regs[MPU6050_REG_INT_STATUS] |= MPU6050_INT_DATA_RDY;
}

bool mpu6050_model_tick(mpu6050_model_t *m)
{
    step_physics(m);
    if (m->regs[MPU6050_REG_PWR_MGMT_1] & MPU6050_PWR1_SLEEP) {
        m->awake_ms = 0;
        m->rate_sum[0] = m->rate_sum[1] = m->rate_sum[2] = 0;
        m->rate_n = 0;
        return false;
    }
    if (m->awake_ms < 0xFFFFFFFFu) {
        m->awake_ms++;
    }
    if (--m->sample_wait_ms != 0u) {
        return false;
    }
    unsigned div1 = m->regs[MPU6050_REG_SMPLRT_DIV] + 1u;
    unsigned dlpf = m->regs[MPU6050_REG_CONFIG] & 7u;
    m->sample_wait_ms = (uint16_t)((dlpf == 0u || dlpf == 7u) ? (div1 + 7u) / 8u : div1);
    latch_sample(m);
    return (m->regs[MPU6050_REG_INT_ENABLE] & MPU6050_INT_DATA_RDY) != 0u;
}

static bool writable(uint8_t reg)
{
    return reg != MPU6050_REG_WHO_AM_I && reg != MPU6050_REG_INT_STATUS &&
           !(reg >= MPU6050_REG_ACCEL_XOUT_H && reg < MPU6050_REG_ACCEL_XOUT_H + 14u);
}

int mpu6050_model_write(mpu6050_model_t *m, const uint8_t *data, size_t len)
{
    if (!mpu6050_model_ready(m)) {
        return -1;
    }
    if (len == 0u) {
        return 0;
    }
    m->ptr = (uint8_t)(data[0] & 0x7Fu);
    for (size_t i = 1; i < len; i++) {
        uint8_t reg = m->ptr;
        if (reg == MPU6050_REG_PWR_MGMT_1 && (data[i] & MPU6050_PWR1_DEVICE_RESET)) {
            reset_regs(m); /* completes at once; DEVICE_RESET reads back 0 */
        } else if (writable(reg)) {
            m->regs[reg] = data[i];
        }
        m->ptr = (uint8_t)((reg + 1u) & 0x7Fu);
    }
    return 0;
}

int mpu6050_model_read(mpu6050_model_t *m, uint8_t *data, size_t len)
{
    if (!mpu6050_model_ready(m)) {
        return -1;
    }
    for (size_t i = 0; i < len; i++) {
        uint8_t reg = m->ptr;
        data[i] = m->regs[reg];
        if (reg == MPU6050_REG_INT_STATUS) {
            m->regs[reg] = 0;
        }
        m->ptr = (uint8_t)((reg + 1u) & 0x7Fu);
    }
    return 0;
}
