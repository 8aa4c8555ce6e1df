/* hal.h: the narrow seam between the portable firmware (app, drivers) and a board (registers, startup, IRQs). */
#ifndef IMUQ_FW_HAL_H
#define IMUQ_FW_HAL_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

/* Result of a bus transaction. Every call returns within its timeout; nothing here can lock up. */
typedef enum {
    HAL_OK = 0,
    HAL_ERR_NACK = 1,    /* no device answered the address (or a data byte was not acknowledged) */
    HAL_ERR_TIMEOUT = 2, /* the bus did not progress within the timeout (stuck SDA/SCL, missing pull-ups) */
    HAL_ERR_BUS = 3,     /* arbitration lost / bus error; the board has reset the peripheral */
    HAL_ERR_ARG = 4      /* length 0 or above HAL_I2C_MAX_LEN */
} hal_status_t;

#define HAL_I2C_MAX_LEN 32u

/* What the board is, for the hello frame. Strings are static, NUL-terminated ASCII. */
typedef struct {
    const char *name;     /* "qemu-m3", "qemu-m0", "stm32f411" */
    const char *cpu;      /* "cortex-m3", ... */
    uint32_t core_hz;     /* CPU clock */
    bool simulated_imu;   /* true: the MPU-6050 on the bus is firmware/sim/mpu6050_model.c */
    uint8_t board_id;     /* small integer for the wire protocol: 1 qemu-m3, 2 qemu-m0, 3 stm32f411 */
} hal_board_info_t;

/* Brings up clocks, the microsecond clock, UART (TX ring, receive interrupt; no receiver yet), the I2C bus and the
 * data-ready interrupt source. Called once, first thing in main(). */
void hal_init(void);
const hal_board_info_t *hal_board_info(void);

/* ---- I2C master (7-bit addresses). Blocking with a timeout in microseconds; only called from thread mode. ---- */
/* Writes len bytes (typically register address then data). */
hal_status_t hal_i2c_write(uint8_t addr7, const uint8_t *data, size_t len, uint32_t timeout_us);
/* Writes wlen bytes, repeated START, reads rlen bytes (register read: wlen = 1 holds the register address). */
hal_status_t hal_i2c_write_read(uint8_t addr7, const uint8_t *wdata, size_t wlen, uint8_t *rdata, size_t rlen,
                                uint32_t timeout_us);

/* ---- UART. TX: bytes go into a ring buffer that the UART interrupt drains; never blocks. ---- */
/* Queues all len bytes or none: returns false (queues nothing) when the ring has fewer than len free bytes. */
bool hal_uart_write(const uint8_t *data, size_t len);
/* Free bytes in the TX ring right now. */
size_t hal_uart_tx_free(void);
/* True when the TX ring is empty and the last byte has left the UART data register. */
bool hal_uart_tx_idle(void);
/* The receiver: the UART receive interrupt calls fn(ctx, byte) for every byte received, in order, in interrupt
 * context (no RX ring: nothing can overflow between the UART and the receiver). fn returns true when the byte
 * completed something the thread must handle (a command), which ends a hal_sleep_until. Until a receiver is set,
 * received bytes are dropped: set it before hal_init (allowed) so that nothing sent early is lost. */
typedef bool (*hal_uart_rx_fn)(void *ctx, uint8_t byte);
void hal_uart_set_receiver(hal_uart_rx_fn fn, void *ctx);
/* Bytes the UART hardware lost before its receive interrupt took them (overrun flag). Monotonic, wraps at 2^32. */
uint32_t hal_uart_rx_overruns(void);

/* ---- Data ready: the sensor's INT line (real board) or the sample-rate timer driving the model (QEMU). ---- */
/* If at least one data-ready event happened since the last call, returns their number (>1 means samples were
 * missed) and stores the microsecond timestamp latched in the interrupt of the most recent one; else returns 0. */
uint32_t hal_data_ready_take(uint32_t *t_us);

/* ---- Sleep ---- */
/* Sleeps (WFI) until one of the things the application waits for: a data-ready event not yet taken, a received
 * command (the receiver returned true), or hal_micros() reaching deadline_us (reached when
 * (int32_t)(now - deadline_us) >= 0, so a deadline lies less than 2^31 us ahead; one in the past returns at once).
 * Nothing else ends it: a board's own periodic interrupts (the QEMU boards' 1 kHz model tick, a UART draining) wake
 * the core, not the caller. The board's wake-up timer ends the sleep at the deadline (stm32f411: TIM2 compare; QEMU
 * boards: the model tick, 1 ms resolution), so no application path needs an interrupt that a board may not have.
 * A wake-up that races with the caller's last check is never lost. May return early; the caller checks again. */
void hal_sleep_until(uint32_t deadline_us);

/* ---- Time ---- */
/* Microseconds since hal_init, monotonic, wraps at 2^32 (71.6 minutes): compare with unsigned subtraction. */
uint32_t hal_micros(void);
/* A free-running count of core-clock-derived ticks for measuring code (board-specific rate: hal_ticks_hz()). */
uint32_t hal_ticks(void);
uint32_t hal_ticks_hz(void);

/* ---- Critical section: nests; restores the previous interrupt mask. ---- */
uint32_t hal_irq_save(void);
void hal_irq_restore(uint32_t saved);

/* ---- Watchdog ---- */
/* Starts the board's watchdog, where the board has one and uses it: from then on the chip resets itself when
 * hal_watchdog_kick has not been called for HAL_WATCHDOG_MS (a main loop that hangs). qemu-m3: the CMSDK APB
 * watchdog of the mps2-an385 (its first expiry raises its interrupt, on NMI; the second resets the system);
 * qemu-m0 (QEMU's nRF51 has no watchdog), stm32f411 (its IWDG is not set up yet) and the Arduino boards (the AVR
 * WDT is left off: a WDT reset loops in the Mega's stock bootloader): none, both calls do nothing.
 * Once started it is not stopped. */
void hal_watchdog_start(void);
/* Feeds the watchdog: the next reset is HAL_WATCHDOG_MS from now. */
void hal_watchdog_kick(void);
/* Longer than the application's longest pass between two kicks (the once-a-second sensor retry), with margin. */
#define HAL_WATCHDOG_MS 3000u

/* ---- Lifetime ---- */
/* Ends the program with a status: on QEMU boards through semihosting SYS_EXIT_EXTENDED (QEMU's exit status is
 * code & 0xFF); on a real board it resets the chip. Does not return. */
void hal_exit(uint32_t code) __attribute__((noreturn));
/* Resets the chip (the host's `reset` command). On QEMU boards it is a system reset through SCB AIRCR. */
void hal_reset(void) __attribute__((noreturn));

/* Exit codes reserved by the boards' fault handlers (distinct from any test's own codes, which stay < 200). */
#define HAL_EXIT_HARDFAULT 250u
#define HAL_EXIT_NMI 251u
#define HAL_EXIT_UNEXPECTED_IRQ 252u
#define HAL_EXIT_MEMFAULT 253u /* MemManage / BusFault / UsageFault on v7-M */

#endif
