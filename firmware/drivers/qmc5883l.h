/* qmc5883l: register-level driver for the QST QMC5883L magnetometer (GY-271, GY-87) over hal.h I2C, polled (its
 * DRDY pin is not used): works the same on the real chip and on the QEMU boards' model. */
#ifndef IMUQ_FW_QMC5883L_H
#define IMUQ_FW_QMC5883L_H

#include <stdbool.h>
#include <stdint.h>

#include "hal.h"

typedef enum {
    QMC5883L_OK = 0,
    QMC5883L_ERR_BUS = 1,       /* an I2C transaction failed (NACK / timeout / bus error): nothing at 0x0D */
    QMC5883L_ERR_CHIP_ID = 2,   /* something answered at 0x0D but its chip id is not 0xFF (value in chip_id) */
    QMC5883L_ERR_VERIFY = 3,    /* CTRL1 / SET-RESET read back differently than written */
    QMC5883L_NOT_READY = 4,     /* read: STATUS.DRDY clear, no new measurement (nothing read) */
    QMC5883L_OVERFLOW = 5       /* read: STATUS.OVL: an axis is out of range, the counts are clipped */
} qmc5883l_status_t;

/* Settings; qmc5883l_config_default: 100 Hz, +-8 G (30 counts per uT: a magnet near the board is still measured,
 * the Earth's 25-65 uT is 750-1950 counts), OSR 512, I2C timeout 2000 us. */
typedef struct {
    uint8_t odr;        /* QMC5883L_ODR_* */
    uint8_t rng;        /* QMC5883L_RNG_2G or QMC5883L_RNG_8G */
    uint32_t timeout_us;
} qmc5883l_config_t;

/* Caller-allocated device state; the counters only grow (wrap at 2^32). */
typedef struct {
    qmc5883l_config_t cfg;
    uint8_t chip_id;       /* last chip id read (0 if none answered) */
    uint32_t i2c_errors;   /* failed transactions */
    uint32_t overflows;    /* measurements read with OVL set */
    uint32_t skipped;      /* reads that found DOR set: the chip overwrote a measurement before it was read */
} qmc5883l_t;

void qmc5883l_config_default(qmc5883l_config_t *cfg);
/* Output data rate, Hz, of cfg (10, 50, 100, 200). */
uint32_t qmc5883l_rate_hz(const qmc5883l_config_t *cfg);
/* Counts -> uT as num / den for cfg's range (the library's imuq_mag_counts_to_ut_q16 takes these): 1 / 120 at
 * +-2 G, 1 / 30 at +-8 G. */
void qmc5883l_scale(const qmc5883l_config_t *cfg, uint32_t *num, uint32_t *den);
/* Probe (chip id), soft reset, SET/RESET period 0x01, DRDY pin off, continuous mode at cfg's rate and range,
 * verified by read-back. Bounded time (a few transactions). */
qmc5883l_status_t qmc5883l_init(qmc5883l_t *dev, const qmc5883l_config_t *cfg);
/* Polls STATUS; when DRDY is set reads the 6 data bytes (which clears DRDY and DOR) into counts[0..2] (x, y, z,
 * chip axes). Returns QMC5883L_OK, QMC5883L_OVERFLOW (counts filled but clipped: not a measurement of the field),
 * QMC5883L_NOT_READY (counts untouched), QMC5883L_ERR_BUS (counts untouched). *skipped is set when DOR was set. */
qmc5883l_status_t qmc5883l_read(qmc5883l_t *dev, int16_t counts[3], bool *skipped);

#endif
