/* data_ready: the HAL's data-ready bookkeeping, shared by the boards (the interrupt source is the board's). */
#include "data_ready.h"

#include "cortexm.h"
#include "hal.h"

static volatile uint32_t g_dr_count;
static volatile uint32_t g_dr_t_us;

void data_ready_signal(uint32_t t_us)
{
    g_dr_t_us = t_us;
    g_dr_count = g_dr_count + 1u;
}

uint32_t hal_data_ready_take(uint32_t *t_us)
{
    uint32_t p = cm_primask_save();
    uint32_t n = g_dr_count;
    g_dr_count = 0;
    *t_us = g_dr_t_us;
    cm_primask_restore(p);
    return n;
}

void hal_wait_for_interrupt(void)
{
    cm_cpsid();
    if (g_dr_count == 0u) {
        cm_wfi_unlock();
    } else {
        cm_cpsie();
    }
}
