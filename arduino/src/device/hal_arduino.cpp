/* hal_arduino: firmware/hal.h on the Arduino AVR core: Serial (behind a TX ring: the application's frames never
 * wait), Wire at 400 kHz, the MPU-6050's INT on an external interrupt, micros(). What differs from the Cortex-M
 * boards: received bytes reach the command decoder when the application next calls the HAL (polled from
 * Serial's 64-byte receive buffer, not in the receive interrupt), Serial does not count the bytes its full
 * receive buffer drops (hal_uart_rx_overruns stays 0), and the AVR core's Wire has no bus timeout. */
#include <Arduino.h>
#include <Wire.h>
#include <avr/wdt.h>

#include "imuq_arduino_config.h"

extern "C" {
#include "hal.h"
}

#if defined(__AVR_ATmega2560__)
static const hal_board_info_t g_info = {"arduino-atmega2560", "atmega2560", F_CPU, false, 4u};
#elif defined(__AVR_ATmega328P__)
static const hal_board_info_t g_info = {"arduino-atmega328p", "atmega328p", F_CPU, false, 4u};
#else
static const hal_board_info_t g_info = {"arduino", "avr", F_CPU, false, 4u};
#endif

static uint8_t g_tx[IMUQ_TX_RING];
static uint16_t g_tx_head, g_tx_tail; /* head: next free, tail: next to send; one slot kept empty */
static hal_uart_rx_fn g_rx_fn;
static void *g_rx_ctx;
static bool g_rx_woke;
static uint32_t g_t0;
static volatile uint32_t g_drdy_count, g_drdy_t;

static uint16_t tx_used(void) { return (uint16_t)((g_tx_head - g_tx_tail) & (IMUQ_TX_RING - 1u)); }

/* the ring into Serial's buffer as far as it has room, and received bytes to the decoder */
static void service(void)
{
    int room = Serial.availableForWrite();
    while (room-- > 0 && g_tx_tail != g_tx_head) {
        Serial.write(g_tx[g_tx_tail]);
        g_tx_tail = (uint16_t)((g_tx_tail + 1u) & (IMUQ_TX_RING - 1u));
    }
    while (Serial.available() > 0) {
        const int b = Serial.read();
        if (b >= 0 && g_rx_fn != 0 && g_rx_fn(g_rx_ctx, (uint8_t)b)) g_rx_woke = true;
    }
}

static void drdy_isr(void)
{
    g_drdy_count++;
    g_drdy_t = micros() - g_t0;
}

extern "C" {

const hal_board_info_t *hal_board_info(void) { return &g_info; }

void hal_init(void)
{
    Serial.begin(IMUQ_BAUD);
    Wire.begin();
    Wire.setClock(400000UL);
    pinMode(IMUQ_INT_PIN, INPUT);
    g_t0 = micros();
    attachInterrupt(digitalPinToInterrupt(IMUQ_INT_PIN), drdy_isr, RISING);
}

static hal_status_t wire_status(uint8_t r)
{
    switch (r) {
    case 0: return HAL_OK;
    case 1: return HAL_ERR_ARG;
    case 2:
    case 3: return HAL_ERR_NACK;
    case 5: return HAL_ERR_TIMEOUT;
    default: return HAL_ERR_BUS;
    }
}

hal_status_t hal_i2c_write(uint8_t addr7, const uint8_t *data, size_t len, uint32_t timeout_us)
{
    (void)timeout_us;
    if (len == 0u || len > HAL_I2C_MAX_LEN) return HAL_ERR_ARG;
    Wire.beginTransmission(addr7);
    Wire.write(data, len);
    return wire_status(Wire.endTransmission(true));
}

hal_status_t hal_i2c_write_read(uint8_t addr7, const uint8_t *wdata, size_t wlen, uint8_t *rdata, size_t rlen,
                                uint32_t timeout_us)
{
    size_t i;
    uint8_t got;
    hal_status_t st;
    (void)timeout_us;
    if (wlen == 0u || wlen > HAL_I2C_MAX_LEN || rlen == 0u || rlen > HAL_I2C_MAX_LEN) return HAL_ERR_ARG;
    Wire.beginTransmission(addr7);
    Wire.write(wdata, wlen);
    st = wire_status(Wire.endTransmission(false)); /* repeated START next */
    if (st != HAL_OK) return st;
    got = Wire.requestFrom(addr7, (uint8_t)rlen, (uint8_t)true);
    if (got != rlen) {
        while (Wire.available() > 0) (void)Wire.read();
        return HAL_ERR_NACK;
    }
    for (i = 0; i < rlen; i++) rdata[i] = (uint8_t)Wire.read();
    return HAL_OK;
}

bool hal_uart_write(const uint8_t *data, size_t len)
{
    size_t i;
    if (len > (size_t)(IMUQ_TX_RING - 1u - tx_used())) {
        service();
        if (len > (size_t)(IMUQ_TX_RING - 1u - tx_used())) return false;
    }
    for (i = 0; i < len; i++) {
        g_tx[g_tx_head] = data[i];
        g_tx_head = (uint16_t)((g_tx_head + 1u) & (IMUQ_TX_RING - 1u));
    }
    service();
    return true;
}

size_t hal_uart_tx_free(void)
{
    service();
    return (size_t)(IMUQ_TX_RING - 1u - tx_used());
}

bool hal_uart_tx_idle(void)
{
    service();
    return g_tx_tail == g_tx_head && Serial.availableForWrite() >= SERIAL_TX_BUFFER_SIZE - 1;
}

void hal_uart_set_receiver(hal_uart_rx_fn fn, void *ctx)
{
    g_rx_ctx = ctx;
    g_rx_fn = fn;
}

uint32_t hal_uart_rx_overruns(void) { return 0u; }

uint32_t hal_data_ready_take(uint32_t *t_us)
{
    uint32_t n, t;
    const uint8_t s = SREG;
    cli();
    n = g_drdy_count;
    t = g_drdy_t;
    g_drdy_count = 0;
    SREG = s;
    if (n != 0u) *t_us = t;
    return n;
}

void hal_sleep_until(uint32_t deadline_us)
{
    for (;;) {
        service();
        if (g_rx_woke) {
            g_rx_woke = false;
            return;
        }
        if (g_drdy_count != 0u) return;
        if ((int32_t)(hal_micros() - deadline_us) >= 0) return;
    }
}

uint32_t hal_micros(void) { return micros() - g_t0; }
uint32_t hal_ticks(void) { return micros(); }
uint32_t hal_ticks_hz(void) { return 1000000UL; }

uint32_t hal_irq_save(void)
{
    const uint8_t s = SREG;
    cli();
    return s;
}

void hal_irq_restore(uint32_t saved) { SREG = (uint8_t)saved; }

/* The watchdog is not armed on the Arduino boards: a reset by the AVR's WDT leaves it running with its shortest
 * timeout, and the Mega's stock bootloader does not clear it, so it would reset in a loop; both calls do nothing
 * (as on qemu-m0 and stm32f411, firmware/hal.h). */
void hal_watchdog_start(void) {}
void hal_watchdog_kick(void) {}

void hal_reset(void)
{
    cli();
    wdt_enable(WDTO_15MS);
    for (;;) {
    }
}

void hal_exit(uint32_t code)
{
    (void)code;
    hal_reset();
}

} /* extern "C" */
