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

/* sum of a[i] * b[i] (Q2.30 x nT) / 2^30, rounded half away from zero */
static int32_t dot_q30(const int32_t a[3], const int32_t b[3])
{
    int64_t s = (int64_t)a[0] * b[0] + (int64_t)a[1] * b[1] + (int64_t)a[2] * b[2];
    uint64_t mag = s < 0 ? (uint64_t)0 - (uint64_t)s : (uint64_t)s;
    mag = (mag + ((uint64_t)1 << 29)) >> 30;
    return s < 0 ? -(int32_t)mag : (int32_t)mag;
}

static int32_t mul30(int32_t a, int32_t b)
{
    return (int32_t)(((int64_t)a * b) / ((int64_t)1 << 30)); /* the matrix only: truncation, |error| < 2^-30 */
}

void qmc5883l_model_field_nt(const qmc5883l_model_t *m, const int32_t q[4], uint32_t ms, int32_t out_nt[3])
{
    const int32_t w = q[0], x = q[1], y = q[2], z = q[3];
    const int32_t one = (int32_t)1 << 30;
    /* the columns of R (body -> earth) are the body axes in earth: body field b_i = column i . earth field */
    int32_t c[3][3];
    c[0][0] = (int32_t)(one - 2 * ((int64_t)mul30(y, y) + mul30(z, z)));
    c[0][1] = (int32_t)(2 * ((int64_t)mul30(x, y) + mul30(w, z)));
    c[0][2] = (int32_t)(2 * ((int64_t)mul30(x, z) - mul30(w, y)));
    c[1][0] = (int32_t)(2 * ((int64_t)mul30(x, y) - mul30(w, z)));
    c[1][1] = (int32_t)(one - 2 * ((int64_t)mul30(x, x) + mul30(z, z)));
    c[1][2] = (int32_t)(2 * ((int64_t)mul30(y, z) + mul30(w, x)));
    c[2][0] = (int32_t)(2 * ((int64_t)mul30(x, z) + mul30(w, y)));
    c[2][1] = (int32_t)(2 * ((int64_t)mul30(y, z) - mul30(w, x)));
    c[2][2] = (int32_t)(one - 2 * ((int64_t)mul30(x, x) + mul30(y, y)));
    const qmc5883l_field_t *f = m->field;
    const int on = f->dist_off_ms > f->dist_on_ms && ms >= f->dist_on_ms && ms < f->dist_off_ms;
    for (unsigned i = 0; i < 3u; i++) {
        out_nt[i] = dot_q30(c[i], f->earth_nt) + (on ? f->dist_nt[i] : 0);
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
        /* counts = nT x per_ut / 1000, rounded half away from zero; |b| is held below 10 G (1e6 nT: 120e6 < 2^31,
         * and far beyond the 16-bit outputs, so the clipping below still happens) */
        const int32_t lim = 1000000;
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
    if (m->wait_ms == 0u) { /* just started: the first measurement one period from now */
        static const uint8_t period_ms[4] = {100u, 20u, 10u, 5u};
        m->wait_ms = period_ms[(m->regs[QMC5883L_REG_CTRL1] >> QMC5883L_ODR_SHIFT) & 3u];
        return;
    }
    if (--m->wait_ms == 0u) {
        measure(m, q);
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
