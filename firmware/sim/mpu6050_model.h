/* mpu6050_model: a register-level simulated MPU-6050 behind the I2C bus (QEMU boards), moved by a deterministic,
 * integer-only motion profile with a known truth. */
#ifndef IMUQ_FW_MPU6050_MODEL_H
#define IMUQ_FW_MPU6050_MODEL_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

/* A segment of constant body rate (chip axes, millidegrees per second, |rate + bias| <= 2,000,000) held for
 * dur_ms. Profiles live in firmware/sim/profiles.json; scripts/gen_sim_profile.py writes them as C. */
typedef struct {
    uint16_t dur_ms;
    int32_t rate_mdps[3];
} sim_segment_t;

typedef struct {
    int32_t q0[4];             /* initial attitude body->earth, Q2.30, w x y z */
    int32_t gyro_bias_mdps[3]; /* added to what the gyro reports, not to the motion */
    uint16_t gyro_noise;       /* uniform integer noise in [-n, n] counts */
    uint16_t accel_noise;
    uint32_t seed;             /* LCG x' = 1664525 x + 1013904223 (mod 2^32) */
    uint16_t n_segments;       /* the segment list repeats */
    const sim_segment_t *segments;
} sim_profile_t;

/* Datasheet timings the model enforces (PS-MPU-6000A rev 3.4): the chip answers on the bus only from its start-up
 * time for register read/write on (section 6.6: 20 ms typical, 100 ms maximum after power-up; the model takes the
 * maximum), and the gyro's zero-rate output settles to within 1 deg/s of its final value in 30 ms after it starts
 * (section 6.1, "ZRO settling"): the model's gyro reads an offset that decays linearly to 0 over the 30 ms after
 * SLEEP is cleared, so a calibration that averages those samples gets a wrong bias. */
#define MPU6050_MODEL_STARTUP_MS 100u
#define MPU6050_MODEL_SETTLE_MS 30u
#define MPU6050_MODEL_SETTLE_MDPS 8000 /* gyro offset right after wake-up, millidegrees per second, every axis */

/* Caller-allocated. Not reentrant: the board serialises tick (interrupt) and bus access (thread, with
 * interrupts masked). */
typedef struct {
    const sim_profile_t *profile;
    int32_t q[4];     /* true attitude, Q2.30, renormalised every 64 steps */
    int32_t dq[4];    /* rotation of one 1 ms step of the current segment, Q2.30 */
    uint16_t seg;     /* current segment */
    uint16_t seg_left_ms;
    uint16_t rate_seg; /* segment of the step just taken */
    int32_t rate_sum[3]; /* the steps' rates since the last sample (mdps): the gyro reports their mean, as its
                            low-pass does (one step per sample at 1 kHz: the step's own rate) */
    uint16_t rate_n;
    uint32_t steps;   /* physics steps (ms) since init */
    uint32_t lcg;
    uint16_t sample_wait_ms;
    uint32_t startup_ms; /* the bus is dead (NACK) until steps reaches this */
    uint32_t awake_ms;   /* ms since SLEEP was last cleared (saturates), for the gyro's settling offset */
    int8_t mount[3];  /* body axis i lies along sensor axis |mount[i]| (1..3) with its sign (mpu6050_model_mount) */
    uint8_t ptr;      /* register pointer (auto-increments) */
    uint8_t who_am_i; /* what WHO_AM_I reads (0x68 on a real MPU-6050) */
    uint8_t regs[128];
} mpu6050_model_t;

/* Power-on state: registers at their reset values (PWR_MGMT_1 = 0x40, asleep), attitude = profile q0; the chip
 * answers on the bus from startup_ms after this call on (MPU6050_MODEL_STARTUP_MS: the datasheet's maximum; a
 * larger value is a sensor that comes up late). */
void mpu6050_model_init(mpu6050_model_t *m, const sim_profile_t *profile, uint8_t who_am_i, uint32_t startup_ms);
/* The chip mounted rotated on the simulated body (init: {1, 2, 3}, aligned): body axis i lies along sensor axis
 * |axes[i]| (1 = X, 2 = Y, 3 = Z) with the sign of axes[i], so the chip reports the body's rate and specific force
 * in its own axes: sensor[|axes[i]| - 1] = sign(axes[i]) * body[i], rounded and noised as the aligned chip (the
 * same counts, moved between registers and negated before they saturate). axes must be a signed permutation of
 * 1, 2, 3; false (nothing changed) otherwise. */
bool mpu6050_model_mount(mpu6050_model_t *m, const int8_t axes[3]);
/* True once the chip answers on the bus (its start-up time has passed). */
bool mpu6050_model_ready(const mpu6050_model_t *m);
/* One 1 ms tick: advances the true attitude by one step of the current segment; when the chip is awake and its
 * sample period (SMPLRT_DIV, DLPF; rounded up to whole ms) has elapsed, latches a new sample into the data
 * registers and sets INT_STATUS.DATA_RDY. Returns true when that sample raises the INT pin (DATA_RDY_EN set). */
bool mpu6050_model_tick(mpu6050_model_t *m);
/* Bus side, 7-bit address already matched. write: data[0] sets the register pointer, further bytes are written
 * with auto-increment (read-only registers ignore writes). read: bytes from the pointer, auto-increment;
 * reading INT_STATUS clears it. Return 0, or -1 (nothing done: the address is not acknowledged) before the
 * start-up time. */
int mpu6050_model_write(mpu6050_model_t *m, const uint8_t *data, size_t len);
int mpu6050_model_read(mpu6050_model_t *m, uint8_t *data, size_t len);

#endif
