/* mpu6050: register-level driver for the InvenSense MPU-6050 over hal.h I2C (works the same on the real chip
 * and on the simulated one). */
#include "mpu6050.h"

#include "mpu6050_regs.h"

#ifndef MPU6050_DEFAULT_SMPLRT_DIV
#define MPU6050_DEFAULT_SMPLRT_DIV 0 /* 1 kHz; a slower board sets its own (the Arduino library: 50 Hz) */
#endif

void mpu6050_config_default(mpu6050_config_t *cfg)
{
    cfg->addr7 = MPU6050_ADDR_AD0_LOW;
    cfg->gyro_fs = 3;
    cfg->accel_fs = 3;
    cfg->dlpf_cfg = 1;
    cfg->smplrt_div = MPU6050_DEFAULT_SMPLRT_DIV;
    cfg->timeout_us = 2000;
}

uint32_t mpu6050_sample_rate_hz(const mpu6050_config_t *cfg)
{
    uint32_t base = (cfg->dlpf_cfg == 0u || cfg->dlpf_cfg == 7u) ? 8000u : 1000u;
    return base / (1u + cfg->smplrt_div);
}

static void count_error(mpu6050_t *dev, hal_status_t st)
{
    dev->i2c_errors++;
    if (st == HAL_ERR_TIMEOUT) {
        dev->i2c_timeouts++;
    }
}

static mpu6050_status_t write_reg(mpu6050_t *dev, uint8_t reg, uint8_t value)
{
    uint8_t buf[2] = {reg, value};
    hal_status_t st = hal_i2c_write(dev->cfg.addr7, buf, 2, dev->cfg.timeout_us);
    if (st != HAL_OK) {
        count_error(dev, st);
        return MPU6050_ERR_BUS;
    }
    return MPU6050_OK;
}

static mpu6050_status_t read_regs(mpu6050_t *dev, uint8_t reg, uint8_t *out, size_t n)
{
    hal_status_t st = hal_i2c_write_read(dev->cfg.addr7, &reg, 1, out, n, dev->cfg.timeout_us);
    if (st != HAL_OK) {
        count_error(dev, st);
        return MPU6050_ERR_BUS;
    }
    return MPU6050_OK;
}

static void delay_us(uint32_t us)
{
    uint32_t t0 = hal_micros();
    while ((uint32_t)(hal_micros() - t0) < us) {
    }
}

mpu6050_status_t mpu6050_init(mpu6050_t *dev, const mpu6050_config_t *cfg)
{
    dev->cfg = *cfg;
    dev->who_am_i = 0;
    mpu6050_status_t st;
    uint8_t v = 0;

    if ((st = write_reg(dev, MPU6050_REG_PWR_MGMT_1, MPU6050_PWR1_DEVICE_RESET)) != MPU6050_OK) {
        return st;
    }
    /* The reset takes up to ~100 ms; DEVICE_RESET reads 1 until it is done. */
    uint32_t t0 = hal_micros();
    for (;;) {
        delay_us(1000);
        if (read_regs(dev, MPU6050_REG_PWR_MGMT_1, &v, 1) == MPU6050_OK && (v & MPU6050_PWR1_DEVICE_RESET) == 0u) {
            break;
        }
        if ((uint32_t)(hal_micros() - t0) > 200000u) {
            return MPU6050_ERR_RESET;
        }
    }
    if ((st = read_regs(dev, MPU6050_REG_WHO_AM_I, &v, 1)) != MPU6050_OK) {
        return st;
    }
    dev->who_am_i = v;
    if (v != MPU6050_WHO_AM_I_VALUE) {
        return MPU6050_ERR_WHO_AM_I;
    }
    const uint8_t regs[6][2] = {
        {MPU6050_REG_PWR_MGMT_1, MPU6050_PWR1_CLKSEL_PLL_XGYRO}, /* wake (SLEEP = 0), PLL on the X gyro */
        {MPU6050_REG_SMPLRT_DIV, cfg->smplrt_div},
        {MPU6050_REG_CONFIG, (uint8_t)(cfg->dlpf_cfg & 7u)},
        {MPU6050_REG_GYRO_CONFIG, (uint8_t)((cfg->gyro_fs & 3u) << 3)},
        {MPU6050_REG_ACCEL_CONFIG, (uint8_t)((cfg->accel_fs & 3u) << 3)},
        {MPU6050_REG_INT_ENABLE, MPU6050_INT_DATA_RDY},
    };
    for (unsigned i = 0; i < 6u; i++) {
        if ((st = write_reg(dev, regs[i][0], regs[i][1])) != MPU6050_OK) {
            return st;
        }
    }
    for (unsigned i = 0; i < 6u; i++) {
        if ((st = read_regs(dev, regs[i][0], &v, 1)) != MPU6050_OK) {
            return st;
        }
        if (v != regs[i][1]) {
            return MPU6050_ERR_VERIFY;
        }
    }
    return MPU6050_OK;
}

static int16_t be16(const uint8_t *p)
{
    uint16_t u = (uint16_t)(((uint16_t)p[0] << 8) | p[1]);
    /* two's-complement reinterpretation without implementation-defined conversion */
    return (u & 0x8000u) ? (int16_t)(-(int32_t)(uint16_t)(~u) - 1) : (int16_t)u;
}

mpu6050_status_t mpu6050_read_sample(mpu6050_t *dev, mpu6050_sample_t *out)
{
    uint8_t b[15];
    mpu6050_status_t st = read_regs(dev, MPU6050_REG_INT_STATUS, b, sizeof b);
    if (st != MPU6050_OK) {
        return st;
    }
    out->ax = be16(&b[1]);
    out->ay = be16(&b[3]);
    out->az = be16(&b[5]);
    out->temp = be16(&b[7]);
    out->gx = be16(&b[9]);
    out->gy = be16(&b[11]);
    out->gz = be16(&b[13]);
    if ((b[0] & MPU6050_INT_DATA_RDY) == 0u) {
        dev->not_ready++;
        return MPU6050_ERR_NOT_READY;
    }
    return MPU6050_OK;
}

const char *mpu6050_status_str(mpu6050_status_t s)
{
    switch (s) {
    case MPU6050_OK: return "ok";
    case MPU6050_ERR_BUS: return "i2c error (no answer at the address, timeout or bus error)";
    case MPU6050_ERR_WHO_AM_I: return "wrong chip: WHO_AM_I is not 0x68";
    case MPU6050_ERR_RESET: return "reset did not complete";
    case MPU6050_ERR_VERIFY: return "configuration read-back mismatch";
    case MPU6050_ERR_NOT_READY: return "data not ready";
    }
    return "?";
}
