/* qemu-m0 board: QEMU microbit (nRF51822, Cortex-M0, 16 MHz): UART0 with TXDRDY/RXDRDY interrupts and the shared
 * SysTick-driven simulated MPU-6050. */
#include "cortexm.h"
#include "hal.h"
#include "qemu_sim.h"
#include "uart_ring.h"

#define CORE_HZ 16000000u
#define UART_BASE 0x40002000u
#define UART_STARTRX REG32(UART_BASE + 0x000u)
#define UART_STARTTX REG32(UART_BASE + 0x008u)
#define UART_RXDRDY REG32(UART_BASE + 0x108u)
#define UART_TXDRDY REG32(UART_BASE + 0x11Cu)
#define UART_ERROR REG32(UART_BASE + 0x124u)
#define UART_INTENSET REG32(UART_BASE + 0x304u) /* bit2 RXDRDY, bit7 TXDRDY, bit9 ERROR */
#define UART_ENABLE REG32(UART_BASE + 0x500u)
#define UART_RXD REG32(UART_BASE + 0x518u)
#define UART_TXD REG32(UART_BASE + 0x51Cu)
#define UART_BAUDRATE REG32(UART_BASE + 0x524u)
#define IRQ_UART0 2u

#ifndef UART_TX_RING
#define UART_TX_RING 512u
#endif

static uint8_t g_txbuf[UART_TX_RING];

static const hal_board_info_t g_info = {"qemu-m0", "cortex-m0", CORE_HZ, true, 2u};

const hal_board_info_t *hal_board_info(void)
{
    return &g_info;
}

void hal_init(void)
{
    uart_ring_init(g_txbuf, UART_TX_RING);
    UART_BAUDRATE = 0x01D7E000u; /* 115200 (no effect in QEMU) */
    UART_ENABLE = 4u;
    UART_TXDRDY = 0u;
    UART_RXDRDY = 0u;
    UART_INTENSET = (1u << 2) | (1u << 7);
    UART_STARTTX = 1u;
    UART_STARTRX = 1u;
    cm_nvic_enable(IRQ_UART0);
    qemu_sim_init(CORE_HZ);
}

/* QEMU's nRF51 has no watchdog (its WDT is not emulated): the application's calls do nothing (hal.h). */
void hal_watchdog_start(void)
{
}

void hal_watchdog_kick(void)
{
}

/* Watchdog: if the TXDRDY interrupt got lost while a byte was pending (QEMU raises the event late when the host
 * side of the chardev was full), pend the UART interrupt so the ring keeps draining. */
void qemu_board_tick_hook(void)
{
    if (uart_ring_tx_busy() && UART_TXDRDY) {
        cm_nvic_pend(IRQ_UART0);
    }
}

void board_uart_tx_start(void)
{
    int b = uart_ring_tx_next();
    if (b >= 0) {
        UART_TXDRDY = 0u;
        UART_TXD = (uint32_t)b;
    }
}

bool board_uart_tx_drained(void)
{
    return true;
}

void UART0_Handler(void);
void UART0_Handler(void)
{
    if (UART_RXDRDY) {
        UART_RXDRDY = 0u;
        uart_ring_rx_byte((uint8_t)UART_RXD);
    }
    if (UART_TXDRDY && uart_ring_tx_busy()) {
        UART_TXDRDY = 0u;
        int b = uart_ring_tx_next();
        if (b >= 0) {
            UART_TXD = (uint32_t)b;
        }
    }
}
