/* qmc5883l: register-level driver for the QST QMC5883L magnetometer over hal.h I2C (datasheet rev 1.0), polled. */
#include "qmc5883l.h"

#include "qmc5883l_regs.h"

void qmc5883l_config_default(qmc5883l_config_t *cfg)
{
    cfg->odr = QMC5883L_ODR_100HZ;
    cfg->rng = QMC5883L_RNG_8G;
    cfg->timeout_us = 2000;
}

uint32_t qmc5883l_rate_hz(const qmc5883l_config_t *cfg)
{
    static const uint8_t hz[4] = {10u, 50u, 100u, 200u};
    return hz[(cfg->odr >> QMC5883L_ODR_SHIFT) & 3u];
}

void qmc5883l_scale(const qmc5883l_config_t *cfg, uint32_t *num, uint32_t *den)
{
    *num = 1u;
    *den = cfg->rng == QMC5883L_RNG_2G ? QMC5883L_COUNTS_PER_UT_2G : QMC5883L_COUNTS_PER_UT_8G;
}

static qmc5883l_status_t write_reg(qmc5883l_t *dev, uint8_t reg, uint8_t value)
{
    uint8_t buf[2] = {reg, value};
    if (hal_i2c_write(QMC5883L_ADDR, buf, 2, dev->cfg.timeout_us) != HAL_OK) {
        dev->i2c_errors++;
        return QMC5883L_ERR_BUS;
    }
    return QMC5883L_OK;
}

static qmc5883l_status_t read_regs(qmc5883l_t *dev, uint8_t reg, uint8_t *out, size_t n)
{
    if (hal_i2c_write_read(QMC5883L_ADDR, &reg, 1, out, n, dev->cfg.timeout_us) != HAL_OK) {
        dev->i2c_errors++;
        return QMC5883L_ERR_BUS;
    }
    return QMC5883L_OK;
}

qmc5883l_status_t qmc5883l_init(qmc5883l_t *dev, const qmc5883l_config_t *cfg)
{
    dev->cfg = *cfg;
    dev->chip_id = 0;
    uint8_t v = 0;
    qmc5883l_status_t st;
    if ((st = read_regs(dev, QMC5883L_REG_CHIP_ID, &v, 1)) != QMC5883L_OK) {
        return st;
    }
    dev->chip_id = v;
    if (v != QMC5883L_CHIP_ID) {
        return QMC5883L_ERR_CHIP_ID;
    }
    /* soft reset: every register to its default (standby), then the recommended SET/RESET period */
    const uint8_t ctrl1 = (uint8_t)(QMC5883L_OSR_512 | cfg->rng | cfg->odr | QMC5883L_MODE_CONT);
    if ((st = write_reg(dev, QMC5883L_REG_CTRL2, QMC5883L_CTRL2_SOFT_RST)) != QMC5883L_OK ||
        (st = write_reg(dev, QMC5883L_REG_SET_RESET, 0x01u)) != QMC5883L_OK ||
        (st = write_reg(dev, QMC5883L_REG_CTRL2, QMC5883L_CTRL2_INT_DIS)) != QMC5883L_OK ||
        (st = write_reg(dev, QMC5883L_REG_CTRL1, ctrl1)) != QMC5883L_OK) {
        return st;
    }
    uint8_t back[3];
    if ((st = read_regs(dev, QMC5883L_REG_CTRL1, back, 3)) != QMC5883L_OK) {
        return st;
    }
    if (back[0] != ctrl1 || back[2] != 0x01u) {
        return QMC5883L_ERR_VERIFY;
    }
    return QMC5883L_OK;
}

static int16_t le16(const uint8_t *p)
{
    uint16_t u = (uint16_t)((unsigned)p[0] | ((unsigned)p[1] << 8));
    return (int16_t)(u <= 0x7FFFu ? (int32_t)u : (int32_t)u - 65536);
}

qmc5883l_status_t qmc5883l_read(qmc5883l_t *dev, int16_t counts[3], bool *skipped)
{
    uint8_t st = 0;
    *skipped = false;
    if (read_regs(dev, QMC5883L_REG_STATUS, &st, 1) != QMC5883L_OK) {
        return QMC5883L_ERR_BUS;
    }
    if ((st & QMC5883L_ST_DRDY) == 0u) {
        return QMC5883L_NOT_READY;
    }
    uint8_t d[6];
    if (read_regs(dev, QMC5883L_REG_X_LSB, d, 6) != QMC5883L_OK) {
        return QMC5883L_ERR_BUS;
    }
    counts[0] = le16(&d[0]);
    counts[1] = le16(&d[2]);
    counts[2] = le16(&d[4]);
    if (st & QMC5883L_ST_DOR) {
        *skipped = true;
        dev->skipped++;
    }
    if (st & QMC5883L_ST_OVL) {
        dev->overflows++;
        return QMC5883L_OVERFLOW;
    }
    return QMC5883L_OK;
}
