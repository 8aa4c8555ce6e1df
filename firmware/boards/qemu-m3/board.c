/* qemu-m3 board: QEMU mps2-an385 (Cortex-M3, 25 MHz): CMSDK APB UART0 with TX/RX interrupts and the shared
 * SysTick-driven simulated MPU-6050. */
#include "cortexm.h"
#include "hal.h"
#include "qemu_sim.h"
#include "uart_ring.h"

#define CORE_HZ 25000000u
#define UART0_BASE 0x40004000u
#define UART_DATA REG32(UART0_BASE + 0x00u)
#define UART_STATE REG32(UART0_BASE + 0x04u) /* bit0 TX full, bit1 RX full, bit3 RX overrun */
#define UART_CTRL REG32(UART0_BASE + 0x08u)  /* bit0 TX en, bit1 RX en, bit2 TX int en, bit3 RX int en */
#define UART_INTCLEAR REG32(UART0_BASE + 0x0Cu)
#define UART_BAUDDIV REG32(UART0_BASE + 0x10u)
#define IRQ_UART0_RX 0u
#define IRQ_UART0_TX 1u

/* CMSDK APB watchdog (ARM DDI0479C, section 4.6) at 0x40008000, clocked like the core; its interrupt is the NMI */
#define WDOG_BASE 0x40008000u
#define WDOG_LOAD REG32(WDOG_BASE + 0x000u)
#define WDOG_CTRL REG32(WDOG_BASE + 0x008u)   /* bit0 INTEN (the counter runs, interrupt), bit1 RESEN */
#define WDOG_INTCLR REG32(WDOG_BASE + 0x00Cu) /* any write: clears the interrupt, reloads the counter */
#define WDOG_MIS REG32(WDOG_BASE + 0x014u)    /* bit0: the watchdog's interrupt is raised */
#define WDOG_LOCK REG32(WDOG_BASE + 0xC00u)   /* 0x1ACCE551 unlocks the other registers, any other value locks */
#define WDOG_UNLOCK 0x1ACCE551u
/* the counter runs down twice before the reset (interrupt, then reset): half the timeout each */
#define WDOG_LOAD_VALUE (CORE_HZ / 1000u * (HAL_WATCHDOG_MS / 2u))

#ifndef UART_TX_RING
#define UART_TX_RING 2048u
#endif

static uint8_t g_txbuf[UART_TX_RING];

static const hal_board_info_t g_info = {"qemu-m3", "cortex-m3", CORE_HZ, true, 1u};

const hal_board_info_t *hal_board_info(void)
{
    return &g_info;
}

void hal_init(void)
{
    uart_ring_init(g_txbuf, UART_TX_RING);
    UART_BAUDDIV = 16u;
    UART_CTRL = 0x0Fu;
    (void)UART_DATA; /* QEMU polls the chardev for input only after the guest has read once */
    UART_INTCLEAR = 0x0Fu;
    cm_nvic_enable(IRQ_UART0_RX);
    cm_nvic_enable(IRQ_UART0_TX);
    qemu_sim_init(CORE_HZ);
}

void hal_watchdog_start(void)
{
    WDOG_LOCK = WDOG_UNLOCK;
    WDOG_LOAD = WDOG_LOAD_VALUE;
    WDOG_INTCLR = 1u;
    WDOG_CTRL = 3u; /* INTEN | RESEN */
    WDOG_LOCK = 0u;
}

void hal_watchdog_kick(void)
{
    WDOG_LOCK = WDOG_UNLOCK;
    WDOG_INTCLR = 1u;
    WDOG_LOCK = 0u;
}

/* The NMI: the watchdog's first expiry (the main loop has not kicked it for HAL_WATCHDOG_MS / 2). Nothing to do:
 * left uncleared, the counter's second expiry resets the system, and the interrupts (the model's tick) run on
 * meanwhile. Any other NMI is a fault, as on every board. */
void WDOG_NMI_Handler(void);
void WDOG_NMI_Handler(void)
{
    if ((WDOG_MIS & 1u) == 0u) {
        hal_exit(HAL_EXIT_NMI);
    }
}

void qemu_board_tick_hook(void)
{
}

void board_uart_tx_start(void)
{
    int b = uart_ring_tx_next();
    if (b >= 0) {
        UART_DATA = (uint32_t)b;
    }
}

bool board_uart_tx_drained(void)
{
    return true;
}

void UART0RX_Handler(void);
void UART0RX_Handler(void)
{
    UART_INTCLEAR = 0x0Au; /* RX and RX overrun */
    while (UART_STATE & 2u) {
        uart_ring_rx_byte((uint8_t)UART_DATA);
    }
    if (UART_STATE & 8u) {
        UART_STATE = 8u; /* write-one-to-clear the overrun */
        uart_ring_rx_lost();
    }
}

void UART0TX_Handler(void);
void UART0TX_Handler(void)
{
    UART_INTCLEAR = 1u;
    int b = uart_ring_tx_next();
    if (b >= 0) {
        UART_DATA = (uint32_t)b;
    }
}
