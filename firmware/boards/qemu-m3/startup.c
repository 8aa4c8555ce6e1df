/* qemu-m3 startup: vector table (16 core + 32 mps2-an385 IRQs) and its interrupt handlers' names; reset and
 * fault handlers: boards/common/startup_common.c (faults exit QEMU with a distinct status through semihosting). */
#include <stdint.h>

#include "startup_common.h"

void SysTick_Handler(void);
void UART0RX_Handler(void);
void UART0TX_Handler(void);
void WDOG_NMI_Handler(void); /* board.c: the CMSDK watchdog's interrupt is the NMI */

typedef void (*vector_t)(void);

__attribute__((section(".isr_vector"), used)) static const vector_t g_vectors[16 + 32] = {
    (vector_t)(uintptr_t)&_estack,
    Reset_Handler,
    WDOG_NMI_Handler,
    HardFault_Handler,
    MemFault_Handler, /* MemManage */
    MemFault_Handler, /* BusFault */
    MemFault_Handler, /* UsageFault */
    0, 0, 0, 0,
    Default_Handler, /* SVCall */
    Default_Handler, /* DebugMon */
    0,
    Default_Handler, /* PendSV */
    SysTick_Handler,
    UART0RX_Handler, /* IRQ 0 */
    UART0TX_Handler, /* IRQ 1 */
    Default_Handler, Default_Handler, Default_Handler, Default_Handler, Default_Handler, Default_Handler,
    Default_Handler, Default_Handler, Default_Handler, Default_Handler, Default_Handler, Default_Handler,
    Default_Handler, Default_Handler, Default_Handler, Default_Handler, Default_Handler, Default_Handler,
    Default_Handler, Default_Handler, Default_Handler, Default_Handler, Default_Handler, Default_Handler,
    Default_Handler, Default_Handler, Default_Handler, Default_Handler, Default_Handler, Default_Handler,
};
