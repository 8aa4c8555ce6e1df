/* The device side of mailbox.h (AVR only): the mailbox, its announcement and the ring. */
#ifndef IMUQ_AVR_MAILBOX_DEV_H
#define IMUQ_AVR_MAILBOX_DEV_H

#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/sleep.h>
#include <stdint.h>

#include "mailbox.h"

static volatile int32_t mb[MB_WORDS];

static inline void mb_ring(uint8_t code)
{
    __asm__ volatile("" ::: "memory");
    GPIOR0 = code;
    __asm__ volatile("" ::: "memory");
}

static inline void mb_announce(void)
{
    const uint16_t a = (uint16_t)(uintptr_t)mb;
    GPIOR1 = (uint8_t)(a & 0xFFu);
    GPIOR2 = (uint8_t)(a >> 8);
}

/* Sleep with interrupts off: simavr ends the run (cpu_Done). */
static inline void mb_halt(void) __attribute__((noreturn));
static inline void mb_halt(void)
{
    cli();
    sleep_enable();
    for (;;) sleep_cpu();
}

#endif
