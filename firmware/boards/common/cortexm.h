/* cortexm: the ARMv6-M / ARMv7-M core registers every board uses (SysTick, NVIC, SCB) and intrinsics. */
#ifndef IMUQ_FW_CORTEXM_H
#define IMUQ_FW_CORTEXM_H

#include <stdint.h>

#define REG32(addr) (*(volatile uint32_t *)(uintptr_t)(addr))

#define SYST_CSR REG32(0xE000E010u) /* bit0 ENABLE, bit1 TICKINT, bit2 CLKSOURCE (1 = core), bit16 COUNTFLAG */
#define SYST_RVR REG32(0xE000E014u)
#define SYST_CVR REG32(0xE000E018u)
#define NVIC_ISER0 REG32(0xE000E100u)
#define NVIC_ICER0 REG32(0xE000E180u)
#define NVIC_ISPR0 REG32(0xE000E200u)
#define NVIC_ICPR0 REG32(0xE000E280u)
#define NVIC_ISER(n) REG32(0xE000E100u + 4u * (uint32_t)(n))
#define NVIC_ICER(n) REG32(0xE000E180u + 4u * (uint32_t)(n))
#define NVIC_ICPR(n) REG32(0xE000E280u + 4u * (uint32_t)(n))
#define NVIC_IPR_BYTE(n) (*(volatile uint8_t *)(uintptr_t)(0xE000E400u + (uint32_t)(n)))
#define SCB_ICSR REG32(0xE000ED04u)  /* bit26 PENDSTSET */
#define SCB_VTOR REG32(0xE000ED08u)  /* ARMv7-M; optional on ARMv6-M (Cortex-M0+ has it, the M0 does not) */
#define SCB_AIRCR REG32(0xE000ED0Cu)
#define SCB_SHCSR REG32(0xE000ED24u)
#define SCB_CPACR REG32(0xE000ED88u)
#define SCB_SHPR3 REG32(0xE000ED20u) /* SysTick priority in bits 31:24 */

#define ICSR_PENDSTSET (1u << 26)
#define ICSR_PENDSTCLR (1u << 25)

static inline uint32_t cm_primask_save(void)
{
    uint32_t p;
    __asm__ volatile("mrs %0, primask\n\tcpsid i" : "=r"(p)::"memory");
    return p;
}

static inline void cm_primask_restore(uint32_t p)
{
    __asm__ volatile("msr primask, %0" ::"r"(p) : "memory");
}

static inline void cm_nvic_enable(uint32_t irq)
{
    NVIC_ISER(irq / 32u) = 1u << (irq % 32u);
}

static inline void cm_nvic_pend(uint32_t irq)
{
    REG32(0xE000E200u + 4u * (irq / 32u)) = 1u << (irq % 32u);
}

/* Sleep until an interrupt (taken at once when unmasked). */
static inline void cm_wfi(void)
{
    __asm__ volatile("wfi" ::: "memory");
}

/* Sleep until an interrupt is pending; with PRIMASK set around the caller's check, a wake-up is never lost
 * (WFI wakes on a pending interrupt even when PRIMASK masks it; the interrupt runs after cpsie). */
static inline void cm_wfi_unlock(void)
{
    __asm__ volatile("wfi\n\tcpsie i\n\tisb" ::: "memory");
}

static inline void cm_cpsid(void)
{
    __asm__ volatile("cpsid i" ::: "memory");
}

static inline void cm_cpsie(void)
{
    __asm__ volatile("cpsie i" ::: "memory");
}

static inline void cm_barrier(void)
{
    __asm__ volatile("dsb\n\tisb" ::: "memory");
}

__attribute__((noreturn)) static inline void cm_system_reset(void)
{
    __asm__ volatile("dsb" ::: "memory");
    SCB_AIRCR = (0x05FAu << 16) | (1u << 2); /* VECTKEY | SYSRESETREQ */
    __asm__ volatile("dsb" ::: "memory");
    for (;;) {
    }
}

#endif
