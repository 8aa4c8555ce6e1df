/* qmc5883l_model: a register-level simulated QMC5883L magnetometer on the QEMU boards' I2C bus: the Earth's field
 * seen from the simulated body (the MPU-6050 model's true attitude), a disturbance and noise, in the registers and
 * status bits the datasheet gives (firmware/drivers/qmc5883l_regs.h). Integer only, deterministic. */
#ifndef IMUQ_FW_QMC5883L_MODEL_H
#define IMUQ_FW_QMC5883L_MODEL_H

#include <stddef.h>
#include <stdint.h>

/* The simulated field: the Earth's (ENU, nT), and a disturbance that moves with the body (a magnet on the board,
 * body axes, nT) added from model ms dist_on_ms to dist_off_ms (dist_off_ms <= dist_on_ms: none). */
typedef struct {
    int32_t earth_nt[3];
    int32_t dist_nt[3];
    uint32_t dist_on_ms, dist_off_ms;
    uint16_t noise; /* uniform integer noise in [-n, n] counts on every axis */
    uint32_t seed;  /* LCG x' = 1664525 x + 1013904223 (mod 2^32) */
} qmc5883l_field_t;

/* Caller-allocated; the board serialises tick (interrupt) and bus access (interrupts masked). */
typedef struct {
    const qmc5883l_field_t *field;
    uint32_t lcg;
    uint32_t steps;    /* model ms since init */
    uint16_t wait_ms;  /* ms to the next measurement (continuous mode) */
    uint8_t ptr;       /* register pointer */
    uint8_t regs[16];
} qmc5883l_model_t;

/* Power-on: registers at their defaults (standby), chip id 0xFF. */
void qmc5883l_model_init(qmc5883l_model_t *m, const qmc5883l_field_t *field);
/* One 1 ms tick with the body's true attitude q (body -> earth, Q2.30 w x y z): in continuous mode, at the output
 * data rate, a new measurement into the data registers (DOR set if the last one was not read, OVL if an axis is
 * clipped to 16 bits), DRDY set. */
void qmc5883l_model_tick(qmc5883l_model_t *m, const int32_t q[4]);
/* The field the body sees at model ms `ms` with attitude q, body axes, nT (the truth of a measurement). */
void qmc5883l_model_field_nt(const qmc5883l_model_t *m, const int32_t q[4], uint32_t ms, int32_t out_nt[3]);
/* Bus side, address matched: write data[0] = register pointer, then data (auto-increment; read-only registers
 * ignore writes; CTRL2.SOFT_RST resets every register). read: from the pointer, auto-increment (0x06 -> 0x00 when
 * CTRL2.ROL_PNT); reading a data register (0x00..0x05) clears DRDY and DOR. Return 0. */
int qmc5883l_model_write(qmc5883l_model_t *m, const uint8_t *data, size_t len);
int qmc5883l_model_read(qmc5883l_model_t *m, uint8_t *data, size_t len);

#endif
