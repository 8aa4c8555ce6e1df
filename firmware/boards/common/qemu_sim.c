/* qemu_sim: what the QEMU boards share: SysTick as the 1 kHz tick that drives the simulated MPU-6050 (and the
 * simulated QMC5883L magnetometer beside it on the bus) and the microsecond clock, the I2C bus in front of the
 * models, data-ready, exit through semihosting. */
#include "qemu_sim.h"

#include "cortexm.h"
#include "data_ready.h"
#include "hal.h"
#include "mpu6050_model.h"
#include "qmc5883l_model.h"
#include "semihost.h"
#include "sim_profiles.h"

#ifndef SIM_PROFILE
#define SIM_PROFILE SIM_PROFILE_TEST
#endif
#ifndef SIM_WHOAMI
#define SIM_WHOAMI 0x68u
#endif
#ifndef SIM_ADDR
#define SIM_ADDR 0x68u /* build with SIM_ADDR=0 to simulate a missing chip (every transfer NACKs) */
#endif
#ifndef SIM_NO_INT
#define SIM_NO_INT 0 /* 1: the chip's INT pin is not wired (samples are latched, no data-ready reaches the core) */
#endif
/* How the simulated chip sits on the body: body x, y, z along the signed sensor axes SIM_MOUNT_X/Y/Z (1 = X,
 * 2 = Y, 3 = Z; -2 = -Y), as mpu6050_model_mount; the firmware's FW_MOUNT undoes it. Default: aligned. */
#ifndef SIM_MOUNT_X
#define SIM_MOUNT_X 1
#endif
#ifndef SIM_MOUNT_Y
#define SIM_MOUNT_Y 2
#endif
#ifndef SIM_MOUNT_Z
#define SIM_MOUNT_Z 3
#endif
#define SIM_ABS_(v) ((v) < 0 ? -(v) : (v))
#define SIM_EVEN_ ((SIM_ABS_(SIM_MOUNT_X) == 1 && SIM_ABS_(SIM_MOUNT_Y) == 2) || \
                   (SIM_ABS_(SIM_MOUNT_X) == 2 && SIM_ABS_(SIM_MOUNT_Y) == 3) || \
                   (SIM_ABS_(SIM_MOUNT_X) == 3 && SIM_ABS_(SIM_MOUNT_Y) == 1))
/* a signed permutation of 1, 2, 3 (the absolute values sum to 6 and multiply to 6), right-handed (an even
 * permutation with an even number of minus signs or an odd one with an odd number): a chip is never mirrored */
typedef char sim_mount_is_a_rotation[(SIM_ABS_(SIM_MOUNT_X) + SIM_ABS_(SIM_MOUNT_Y) + SIM_ABS_(SIM_MOUNT_Z) == 6 &&
                                      SIM_ABS_(SIM_MOUNT_X) * SIM_ABS_(SIM_MOUNT_Y) * SIM_ABS_(SIM_MOUNT_Z) == 6 &&
                                      (SIM_EVEN_ ? 1 : 0) == ((SIM_MOUNT_X) * (SIM_MOUNT_Y) * (SIM_MOUNT_Z) > 0 ? 1 : 0))
                                         ? 1 : -1];
/* The magnetometer (firmware/sim/qmc5883l_model.c) at its address 0x0D; SIM_MAG=0 builds a board without one
 * (every transfer to 0x0D NACKs: the firmware stays 6-axis and says so in HELLO). Its field: the Earth's, 50 uT,
 * inclination 60 deg (down), declination +5 deg (east), in ENU nT; a magnet on the board (body axes, nT) from model
 * ms SIM_MAG_DIST_ON_MS to SIM_MAG_DIST_OFF_MS (equal: none); noise in counts. */
#ifndef SIM_MAG
#define SIM_MAG 1
#endif
#ifndef SIM_MAG_DIST_ON_MS
#define SIM_MAG_DIST_ON_MS 0u
#endif
#ifndef SIM_MAG_DIST_OFF_MS
#define SIM_MAG_DIST_OFF_MS 0u
#endif
#ifndef SIM_MAG_DIST_NT
#if defined(SIM_MAG_DIST_SAT) && SIM_MAG_DIST_SAT
#define SIM_MAG_DIST_NT {1500000, 0, 0} /* 1.5 mT: beyond the +-8 G range's 1.09 mT on x, the chip flags OVL */
#else
#define SIM_MAG_DIST_NT {60000, -40000, 30000} /* 78 uT: the norm and the dip change at every attitude */
#endif
#endif
#ifndef SIM_MAG_NOISE
#define SIM_MAG_NOISE 4u /* counts: +-0.13 uT at +-8 G */
#endif
#define SIM_MAG_ADDR 0x0Du
static const qmc5883l_field_t g_mag_field = {{2179, 24905, -43301}, SIM_MAG_DIST_NT, SIM_MAG_DIST_ON_MS,
                                             SIM_MAG_DIST_OFF_MS, SIM_MAG_NOISE, 777u};

#ifndef SIM_HANG_AT_MS
#define SIM_HANG_AT_MS 0u /* > 0: the first bus transfer from this model ms on never returns (once per power-on) */
#endif
#ifndef SIM_STARTUP_MS
#define SIM_STARTUP_MS MPU6050_MODEL_STARTUP_MS /* larger: a sensor that answers late (NACKs until then) */
#endif

/* The simulated chip is not part of the microcontroller: a reset of the core (the host's RESET command, a
 * watchdog) does not reset it, and the body it sits on keeps moving. So the model lives in .noinit (common.ld),
 * which Reset_Handler neither loads nor zeroes and a system reset leaves as it was (QEMU's RAM, like a real SRAM,
 * keeps its contents across a reset; QEMU starts with it zeroed). `state` says whether it holds a whole model:
 * SIM_STATE_RUNNING between ticks, SIM_STATE_TICKING while a tick changes it (a reset in that moment leaves a model
 * half stepped: the next boot powers a new one on), anything else at power-on. */
#define SIM_STATE_RUNNING 0x51534D31u /* "QSM1" */
#define SIM_STATE_TICKING 0x51534D54u /* "QSMT" */
typedef struct {
    volatile uint32_t state;
    uint32_t hung; /* SIM_HANG_AT_MS has struck since power-on */
    mpu6050_model_t model;
    qmc5883l_model_t mag;
} sim_keep_t;
static sim_keep_t g_keep __attribute__((section(".noinit")));
static volatile uint32_t g_ms;
static uint32_t g_reload;   /* SysTick counts per ms - 1 */
static uint32_t g_per_us;   /* SysTick counts per us */
static uint32_t g_core_hz;

void qemu_sim_init(uint32_t core_hz)
{
    g_core_hz = core_hz;
    g_reload = core_hz / 1000u - 1u;
    g_per_us = core_hz / 1000000u;
    if (g_keep.state == SIM_STATE_RUNNING && g_keep.model.profile == &SIM_PROFILE) {
        /* a reset, not a power-on: the chip and its motion run on from where they are (its registers too: the
         * driver's bring-up resets them). The core's clock starts again at 0, the model's does not: the sample the
         * firmware stamps t_us after this boot is the one of model ms `steps` + t_us / 1000 (imuq.fwprofile). */
        semihost_write_u32("qemu-sim: reset; model ms", g_keep.model.steps);
    } else {
        mpu6050_model_init(&g_keep.model, &SIM_PROFILE, (uint8_t)SIM_WHOAMI, (uint32_t)SIM_STARTUP_MS);
        qmc5883l_model_init(&g_keep.mag, &g_mag_field);
        static const int8_t mount[3] = {SIM_MOUNT_X, SIM_MOUNT_Y, SIM_MOUNT_Z};
        (void)mpu6050_model_mount(&g_keep.model, mount); /* checked at build time (sim_mount_is_a_rotation) */
        g_keep.hung = 0u;
        g_keep.state = SIM_STATE_RUNNING;
    }
    SYST_RVR = g_reload;
    SYST_CVR = 0;
    SYST_CSR = 7u; /* core clock, interrupt, enable */
}

void SysTick_Handler(void);
void SysTick_Handler(void)
{
    uint32_t ms = g_ms + 1u;
    g_ms = ms;
    g_keep.state = SIM_STATE_TICKING;
    bool drdy = mpu6050_model_tick(&g_keep.model);
    if (SIM_MAG) {
        qmc5883l_model_tick(&g_keep.mag, g_keep.model.q); /* the same body: the MPU-6050 model's true attitude */
    }
    g_keep.state = SIM_STATE_RUNNING;
    if (drdy && !SIM_NO_INT) {
        data_ready_signal(ms * 1000u);
    }
    qemu_board_tick_hook();
}

/* ms count and SysTick value read consistently (a wrap not yet serviced counts as the next ms). */
static void now(uint32_t *ms, uint32_t *val)
{
    uint32_t p = cm_primask_save();
    uint32_t m = g_ms;
    uint32_t v = SYST_CVR;
    if (SCB_ICSR & ICSR_PENDSTSET) {
        m++;
        v = SYST_CVR;
    }
    cm_primask_restore(p);
    *ms = m;
    *val = v;
}

uint32_t hal_micros(void)
{
    uint32_t ms, v;
    now(&ms, &v);
    return ms * 1000u + (g_reload - v) / g_per_us;
}

uint32_t hal_ticks(void)
{
    uint32_t ms, v;
    now(&ms, &v);
    return ms * (g_reload + 1u) + (g_reload - v);
}

uint32_t hal_ticks_hz(void)
{
    return g_core_hz;
}

/* The wake-up timer of hal_sleep_until is the model tick itself: it wakes the core every ms and the sleep checks
 * its deadline (1 ms resolution); nothing to arm. */
void board_wake_at(uint32_t deadline_us)
{
    (void)deadline_us;
}

void board_wake_cancel(void)
{
}


/* The SIM_HANG_AT_MS fault (the imuq-hang images): a bus transfer that never returns, as a driver waiting forever
 * on a flag would, with interrupts on (the model's tick runs on, the body keeps moving): what a watchdog is for.
 * Once per power-on: the warm boot after the watchdog's reset flies on. */
static void sim_hang(void)
{
#if SIM_HANG_AT_MS > 0
    if (g_keep.hung == 0u && g_keep.model.steps >= SIM_HANG_AT_MS) {
        g_keep.hung = 1u;
        semihost_write_u32("qemu-sim: bus hangs; model ms", g_keep.model.steps);
        for (;;) {
            cm_wfi();
        }
    }
#endif
}

hal_status_t hal_i2c_write(uint8_t addr7, const uint8_t *data, size_t len, uint32_t timeout_us)
{
    sim_hang();
    (void)timeout_us; /* the model answers at once */
    if (len == 0u || len > HAL_I2C_MAX_LEN) {
        return HAL_ERR_ARG;
    }
    if (SIM_MAG && addr7 == SIM_MAG_ADDR) {
        uint32_t p = cm_primask_save();
        (void)qmc5883l_model_write(&g_keep.mag, data, len);
        cm_primask_restore(p);
        return HAL_OK;
    }
    if (addr7 != SIM_ADDR) {
        return HAL_ERR_NACK;
    }
    uint32_t p = cm_primask_save();
    int rc = mpu6050_model_write(&g_keep.model, data, len);
    cm_primask_restore(p);
    return rc == 0 ? HAL_OK : HAL_ERR_NACK;
}

hal_status_t hal_i2c_write_read(uint8_t addr7, const uint8_t *wdata, size_t wlen, uint8_t *rdata, size_t rlen,
                                uint32_t timeout_us)
{
    (void)timeout_us;
    sim_hang();
    if (wlen == 0u || wlen > HAL_I2C_MAX_LEN || rlen == 0u || rlen > HAL_I2C_MAX_LEN) {
        return HAL_ERR_ARG;
    }
    if (SIM_MAG && addr7 == SIM_MAG_ADDR) {
        uint32_t p = cm_primask_save();
        (void)qmc5883l_model_write(&g_keep.mag, wdata, wlen);
        (void)qmc5883l_model_read(&g_keep.mag, rdata, rlen);
        cm_primask_restore(p);
        return HAL_OK;
    }
    if (addr7 != SIM_ADDR) {
        return HAL_ERR_NACK;
    }
    uint32_t p = cm_primask_save(); /* the whole transfer is atomic against the tick that latches samples */
    int rc = mpu6050_model_write(&g_keep.model, wdata, wlen);
    if (rc == 0) {
        rc = mpu6050_model_read(&g_keep.model, rdata, rlen);
    }
    cm_primask_restore(p);
    return rc == 0 ? HAL_OK : HAL_ERR_NACK;
}

void hal_exit(uint32_t code)
{
    semihost_exit(code);
}
