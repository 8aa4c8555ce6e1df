/* data_ready: the HAL's data-ready bookkeeping, shared by the boards (the interrupt source is the board's). */
#ifndef IMUQ_FW_DATA_READY_H
#define IMUQ_FW_DATA_READY_H

#include <stdint.h>

/* From the board's data-ready interrupt (EXTI pin, or the QEMU model's tick): one more sample is ready, latched at
 * t_us. Implements hal_data_ready_take and hal_wait_for_interrupt on top of it. */
void data_ready_signal(uint32_t t_us);

#endif
