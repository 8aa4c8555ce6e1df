/* Cortex-M startup shared by every board: reset handler (board hook, .data copy, .bss zero, main) and fault handlers. */
#include "startup_common.h"

#include "hal.h"

extern uint32_t _sidata, _sdata, _edata, _sbss, _ebss;
int main(void);

__attribute__((weak)) void board_early_init(void)
{
}

void Reset_Handler(void)
{
    board_early_init();
    uint32_t *src = &_sidata;
    for (uint32_t *dst = &_sdata; dst < &_edata;) {
        *dst++ = *src++;
    }
    for (uint32_t *dst = &_sbss; dst < &_ebss;) {
        *dst++ = 0u;
    }
    (void)main();
    hal_exit(0u);
}

void HardFault_Handler(void)
{
    hal_exit(HAL_EXIT_HARDFAULT);
}

void NMI_Handler(void)
{
    hal_exit(HAL_EXIT_NMI);
}

void MemFault_Handler(void)
{
    hal_exit(HAL_EXIT_MEMFAULT);
}

void Default_Handler(void)
{
    hal_exit(HAL_EXIT_UNEXPECTED_IRQ);
}
