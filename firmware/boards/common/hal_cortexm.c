/* hal_cortexm: the HAL calls that are plain Cortex-M core operations (critical section, reset), for every board. */
#include "cortexm.h"
#include "hal.h"

uint32_t hal_irq_save(void)
{
    return cm_primask_save();
}

void hal_irq_restore(uint32_t saved)
{
    cm_primask_restore(saved);
}

void hal_reset(void)
{
    cm_system_reset();
}
