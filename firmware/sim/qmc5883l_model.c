/* qmc5883l_model: a register-level simulated QMC5883L magnetometer on the QEMU boards' I2C bus. */
#include "qmc5883l_model.h"

#include "../drivers/qmc5883l_regs.h"

static void reset_regs(qmc5883l_model_t *m)
{
    for (unsigned i = 0; i < sizeof m->regs; i++) {
        m->regs[i] = 0;
    }
    m->regs[QMC5883L_REG_CHIP_ID] = QMC5883L_CHIP_ID;
    m->wait_ms = 0;
}

void qmc5883l_model_init(qmc5883l_model_t *m, const qmc5883l_field_t *field)
{
    m->field = field;
    m->lcg = field->seed;
    m->steps = 0;
    m->ptr = 0;
    reset_regs(m);
}

/* q (Q2.30) x v (nT) / 2^30, rounded half away from zero (sign-magnitude: no shift of a negative value) */
static int32_t mul_q30(int32_t q, int32_t v)
{
    int64_t p = (int64_t)q * v;
    uint64_t mag = p < 0 ? (uint64_t)0 - (uint64_t)p : (uint64_t)p;
    mag = (mag + ((uint64_t)1 << 29)) >> 30;
    return p < 0 ? -(int32_t)mag : (int32_t)mag;
}

/* a x b, a unit-less Q2.30, b nT */
static void cross(const int32_t a[3], const int32_t b[3], int32_t out[3])
{
    static const unsigned char next[3] = {1u, 2u, 0u}, prev[3] = {2u, 0u, 1u}; /* (i + 1) % 3, (i + 2) % 3 */
    for (unsigned i = 0; i < 3u; i++) {
        out[i] = mul_q30(a[next[i]], b[prev[i]]) - mul_q30(a[prev[i]], b[next[i]]);
    }
}

void qmc5883l_model_field_nt(const qmc5883l_model_t *m, const int32_t q[4], uint32_t ms, int32_t out_nt[3])
{
    /* earth -> body is the inverse rotation: with u = -(x, y, z), t = 2 u x B, b = B + w t + u x t */
    const qmc5883l_field_t *f = m->field;
    const int32_t u[3] = {-q[1], -q[2], -q[3]};
    int32_t t[3], c[3];
    cross(u, f->earth_nt, t);
    for (unsigned i = 0; i < 3u; i++) {
        t[i] *= 2; /* |t| <= 2 |B| < 2^31 */
    }
    cross(u, t, c);
    const int on = f->dist_off_ms > f->dist_on_ms && ms >= f->dist_on_ms && ms < f->dist_off_ms;
    for (unsigned i = 0; i < 3u; i++) {
        out_nt[i] = f->earth_nt[i] + mul_q30(q[0], t[i]) + c[i] + (on ? f->dist_nt[i] : 0);
    }
}

static int32_t noise(qmc5883l_model_t *m, uint16_t n)
{
    m->lcg = m->lcg * 1664525u + 1013904223u;
    return (int32_t)((m->lcg >> 8) % (2u * n + 1u)) - (int32_t)n;
}

static void measure(qmc5883l_model_t *m, const int32_t q[4])
{
    int32_t b[3];
    qmc5883l_model_field_nt(m, q, m->steps, b);
    const int32_t per_ut = (m->regs[QMC5883L_REG_CTRL1] & QMC5883L_RNG_8G) ? (int32_t)QMC5883L_COUNTS_PER_UT_8G
                                                                            : (int32_t)QMC5883L_COUNTS_PER_UT_2G;
    uint8_t st = (uint8_t)(m->regs[QMC5883L_REG_STATUS] & QMC5883L_ST_DRDY ? QMC5883L_ST_DOR : 0u);
    st = (uint8_t)(st | (m->regs[QMC5883L_REG_STATUS] & QMC5883L_ST_DOR)); /* DOR stays until a data read */
    for (unsigned i = 0; i < 3u; i++) {
        /* counts = nT x per_ut / 1000, rounded half away from zero; |b| is held within 20 G (2e6 nT: x 120 <
         * 2^31, and beyond the 16-bit outputs at either range, 2.7 G / 10.9 G, so the clipping below happens) */
        const int32_t lim = 2000000;
        const int32_t v = b[i] > lim ? lim : (b[i] < -lim ? -lim : b[i]);
        const uint32_t mag = (uint32_t)(v < 0 ? -v : v) * (uint32_t)per_ut;
        int32_t c = (int32_t)((mag + 500u) / 1000u);
        c = (v < 0 ? -c : c) + noise(m, m->field->noise);
        if (c > 32767 || c < -32768) {
            st |= QMC5883L_ST_OVL;
            c = c > 0 ? 32767 : -32768;
        }
        uint16_t u = (uint16_t)(c < 0 ? (uint32_t)(c + 65536) : (uint32_t)c);
        m->regs[2u * i] = (uint8_t)(u & 0xFFu);
        m->regs[2u * i + 1u] = (uint8_t)(u >> 8);
    }
    m->regs[QMC5883L_REG_STATUS] = (uint8_t)(st | QMC5883L_ST_DRDY);
}

void qmc5883l_model_tick(qmc5883l_model_t *m, const int32_t q[4])
{
    m->steps++;
    if ((m->regs[QMC5883L_REG_CTRL1] & QMC5883L_MODE_MASK) != QMC5883L_MODE_CONT) {
        m->wait_ms = 0;
        return;
    }
    if (m->wait_ms != 0u) { /* (0: just started: the first measurement one period from now) */
        if (--m->wait_ms != 0u) return;
        measure(m, q);
    }
    {
        static const uint8_t period_ms[4] = {100u, 20u, 10u, 5u};
        m->wait_ms = period_ms[(m->regs[QMC5883L_REG_CTRL1] >> QMC5883L_ODR_SHIFT) & 3u];
    }
}

int qmc5883l_model_write(qmc5883l_model_t *m, const uint8_t *data, size_t len)
{
    if (len == 0u) {
        return 0;
    }
    m->ptr = data[0];
    for (size_t i = 1; i < len; i++) {
        uint8_t reg = m->ptr;
        if (reg == QMC5883L_REG_CTRL2 && (data[i] & QMC5883L_CTRL2_SOFT_RST)) {
            reset_regs(m); /* SOFT_RST reads back 0 */
        } else if (reg == QMC5883L_REG_CTRL1 || reg == QMC5883L_REG_CTRL2 || reg == QMC5883L_REG_SET_RESET) {
            m->regs[reg] = data[i];
        }
        m->ptr = (uint8_t)(reg + 1u);
    }
    return 0;
}

int qmc5883l_model_read(qmc5883l_model_t *m, uint8_t *data, size_t len)
{
    for (size_t i = 0; i < len; i++) {
        uint8_t reg = m->ptr;
        data[i] = reg < sizeof m->regs ? m->regs[reg] : 0u;
        if (reg <= 0x05u) {
            m->regs[QMC5883L_REG_STATUS] &= (uint8_t)~(QMC5883L_ST_DRDY | QMC5883L_ST_DOR);
        }
        if (reg == QMC5883L_REG_STATUS && (m->regs[QMC5883L_REG_CTRL2] & QMC5883L_CTRL2_ROL_PNT)) {
            m->ptr = 0;
        } else {
            m->ptr = (uint8_t)(reg + 1u);
        }
    }
    return 0;
}
