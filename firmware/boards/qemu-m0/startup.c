/* qemu-m0 startup: vector table (16 core + 32 nRF51 IRQs) and its interrupt handlers' names; reset and
 * fault handlers: boards/common/startup_common.c (faults exit QEMU with a distinct status through semihosting). */
#include <stdint.h>

#include "startup_common.h"

void SysTick_Handler(void);
void UART0_Handler(void);

typedef void (*vector_t)(void);

__attribute__((section(".isr_vector"), used)) static const vector_t g_vectors[16 + 32] = {
    (vector_t)(uintptr_t)&_estack,
    Reset_Handler,
    NMI_Handler,
    HardFault_Handler,
    0, 0, 0, 0, 0, 0, 0,
    Default_Handler, /* SVCall */
    0, 0,
    Default_Handler, /* PendSV */
    SysTick_Handler,
    Default_Handler, /* 0 POWER_CLOCK */
    Default_Handler, /* 1 RADIO */
    UART0_Handler,   /* 2 UART0 */
    Default_Handler, Default_Handler, Default_Handler, Default_Handler, Default_Handler, Default_Handler,
    Default_Handler, Default_Handler, Default_Handler, Default_Handler, Default_Handler, Default_Handler,
    Default_Handler, Default_Handler, Default_Handler, Default_Handler, Default_Handler, Default_Handler,
    Default_Handler, Default_Handler, Default_Handler, Default_Handler, Default_Handler, Default_Handler,
    Default_Handler, Default_Handler, Default_Handler, Default_Handler, Default_Handler,
};
