/* stm32f411 board (WeAct Black Pill, Cortex-M4F): register-level RCC (96 MHz from the 25 MHz HSE), USART1
 * PA9/PA10 921600 baud by interrupt, I2C1 PB6/PB7 400 kHz (polled, every wait bounded), MPU-6050 INT on
 * PA0/EXTI0, TIM2 as the 32-bit 1 MHz clock, DWT cycle counter for measurements. No vendor HAL. */
#include "cortexm.h"
#include "data_ready.h"
#include "hal.h"
#include "uart_ring.h"

#define CORE_HZ 96000000u
#define APB1_HZ 48000000u
#define APB2_HZ 96000000u
#define UART_BAUD 921600u
#define I2C_HZ 400000u

/* Register addresses and bits: RM0383 (STM32F411xC/E reference manual), checked against ST's CMSIS device header
 * stm32f411xe.h (cmsis_device_f4). */
#define RCC_BASE 0x40023800u
#define RCC_CR REG32(RCC_BASE + 0x00u)      /* HSION 0, HSIRDY 1, HSEON 16, HSERDY 17, HSEBYP 18, CSSON 19,
                                               PLLON 24, PLLRDY 25, PLLI2SON 26, PLLI2SRDY 27 */
#define RCC_PLLCFGR REG32(RCC_BASE + 0x04u) /* PLLM 5:0, PLLN 14:6, PLLP 17:16, PLLSRC 22, PLLQ 27:24 */
#define RCC_CFGR REG32(RCC_BASE + 0x08u)    /* SW 1:0, SWS 3:2, HPRE 7:4, PPRE1 12:10, PPRE2 15:13 */
#define RCC_CIR REG32(RCC_BASE + 0x0Cu)
#define RCC_AHB1RSTR REG32(RCC_BASE + 0x10u) /* GPIOA 0, GPIOB 1 */
#define RCC_AHB2RSTR REG32(RCC_BASE + 0x14u) /* OTGFS 7 */
#define RCC_APB1RSTR REG32(RCC_BASE + 0x20u) /* TIM2 0, I2C1 21 */
#define RCC_APB2RSTR REG32(RCC_BASE + 0x24u) /* USART1 4, SYSCFG 14 */
#define RCC_AHB1ENR REG32(RCC_BASE + 0x30u)
#define RCC_AHB2ENR REG32(RCC_BASE + 0x34u)
#define RCC_APB1ENR REG32(RCC_BASE + 0x40u)  /* TIM2 0, I2C1 21, PWR 28 */
#define RCC_APB2ENR REG32(RCC_BASE + 0x44u)  /* USART1 4, SYSCFG 14 */
#define FLASH_ACR REG32(0x40023C00u)         /* LATENCY 3:0, PRFTEN 8, ICEN 9, DCEN 10, ICRST 11, DCRST 12 */
#define PWR_CR REG32(0x40007000u)            /* VOS 15:14: 01 scale 3, 10 scale 2, 11 scale 1 (<= 100 MHz) */
#define PWR_CSR REG32(0x40007004u)           /* VOSRDY 14 */

#define CR_HSION (1u << 0)
#define CR_HSIRDY (1u << 1)
#define CR_HSEON (1u << 16)
#define CR_HSERDY (1u << 17)
#define CR_HSEBYP (1u << 18)
#define CR_CSSON (1u << 19)
#define CR_PLLON (1u << 24)
#define CR_PLLRDY (1u << 25)
#define CR_PLLI2SON (1u << 26)
#define CR_PLLI2SRDY (1u << 27)
#define CFGR_SW_HSI 0u
#define CFGR_SW_PLL 2u
#define CFGR_SWS(v) (((v) >> 2) & 3u)
#define ACR_LATENCY_3WS 3u
#define ACR_PRFTEN (1u << 8)
#define ACR_ICEN (1u << 9)
#define ACR_DCEN (1u << 10)
#define ACR_ICRST (1u << 11)
#define ACR_DCRST (1u << 12)
#define PWR_VOS_SCALE1 (3u << 14)
#define PWR_VOSRDY (1u << 14)

#define GPIOA_BASE 0x40020000u
#define GPIOB_BASE 0x40020400u
#define GPIO_MODER(b) REG32((b) + 0x00u)
#define GPIO_OTYPER(b) REG32((b) + 0x04u)
#define GPIO_OSPEEDR(b) REG32((b) + 0x08u)
#define GPIO_PUPDR(b) REG32((b) + 0x0Cu)
#define GPIO_IDR(b) REG32((b) + 0x10u)
#define GPIO_BSRR(b) REG32((b) + 0x18u)
#define GPIO_AFRL(b) REG32((b) + 0x20u)
#define GPIO_AFRH(b) REG32((b) + 0x24u)

#define SYSCFG_EXTICR1 REG32(0x40013808u)
#define EXTI_BASE 0x40013C00u
#define EXTI_IMR REG32(EXTI_BASE + 0x00u)
#define EXTI_RTSR REG32(EXTI_BASE + 0x08u)
#define EXTI_PR REG32(EXTI_BASE + 0x14u)

#define USART1_BASE 0x40011000u
#define USART_SR REG32(USART1_BASE + 0x00u) /* bit3 ORE, bit5 RXNE, bit7 TXE */
#define USART_DR REG32(USART1_BASE + 0x04u)
#define USART_BRR REG32(USART1_BASE + 0x08u)
#define USART_CR1 REG32(USART1_BASE + 0x0Cu) /* bit13 UE, bit7 TXEIE, bit5 RXNEIE, bit3 TE, bit2 RE */

#define I2C1_BASE 0x40005400u
#define I2C_CR1 REG32(I2C1_BASE + 0x00u) /* bit0 PE, bit8 START, bit9 STOP, bit10 ACK, bit11 POS, bit15 SWRST */
#define I2C_CR2 REG32(I2C1_BASE + 0x04u)
#define I2C_DR REG32(I2C1_BASE + 0x10u)
#define I2C_SR1 REG32(I2C1_BASE + 0x14u) /* SB 0, ADDR 1, BTF 2, RXNE 6, TXE 7, BERR 8, ARLO 9, AF 10 */
#define I2C_SR2 REG32(I2C1_BASE + 0x18u) /* BUSY 1 */
#define I2C_CCR REG32(I2C1_BASE + 0x1Cu)
#define I2C_TRISE REG32(I2C1_BASE + 0x20u)

#define TIM2_BASE 0x40000000u
#define TIM2_CR1 REG32(TIM2_BASE + 0x00u)
#define TIM2_DIER REG32(TIM2_BASE + 0x0Cu) /* bit1 CC1IE */
#define TIM2_SR REG32(TIM2_BASE + 0x10u)   /* bit1 CC1IF (rc_w0: write 0 clears, 1 leaves it) */
#define TIM2_EGR REG32(TIM2_BASE + 0x14u)
#define TIM2_CCR1 REG32(TIM2_BASE + 0x34u)
#define TIM2_CNT REG32(TIM2_BASE + 0x24u)
#define TIM2_PSC REG32(TIM2_BASE + 0x28u)
#define TIM2_ARR REG32(TIM2_BASE + 0x2Cu)

#define DEMCR REG32(0xE000EDFCu)
#define DWT_CTRL REG32(0xE0001000u)
#define DWT_CYCCNT REG32(0xE0001004u)

#define IRQ_EXTI0 6u
#define IRQ_TIM2 28u
#define IRQ_USART1 37u
#define TIM_CC1 (1u << 1) /* DIER.CC1IE, SR.CC1IF */

#define UART_TX_RING 4096u

static uint8_t g_txbuf[UART_TX_RING];

static const hal_board_info_t g_info = {"stm32f411", "cortex-m4f", CORE_HZ, false, 3u};

const hal_board_info_t *hal_board_info(void)
{
    return &g_info;
}

/* The IWDG is not set up yet: the application's watchdog calls do nothing on this board (hal.h). */
void hal_watchdog_start(void)
{
}

void hal_watchdog_kick(void)
{
}

/* 96 MHz SYSCLK from the PLL: HSE 25 MHz / M 25 * N 192 / P 2 (USB clock / Q 4 = 48 MHz). If the crystal does not
 * start, the same PLL runs from HSI 16 MHz (M 16). Flash 3 wait states (RM0383 table 6: 90-100 MHz at 2.7-3.6 V),
 * voltage scale 1 (up to 100 MHz), APB1 48 MHz (max 50), APB2 96 (max 100).
 * Correct from any prior clock state, not only the reset one: after ST's bootloader (dfu-util ... :leave), or a
 * debugger's jump, the PLL may be running and be the system clock, and PLLCFGR and PWR_CR.VOS can only be changed
 * with the PLL off (RM0383 6.3.2, 5.4.1), which in turn cannot be stopped while it clocks the core. So: HSI on, the
 * core onto HSI, prescalers to reset, both PLLs off, then the configuration as from reset. */
static void clock_init(void)
{
    RCC_CR |= CR_HSION;
    while (!(RCC_CR & CR_HSIRDY)) {
    }
    RCC_CFGR = (RCC_CFGR & ~3u) | CFGR_SW_HSI;
    while (CFGR_SWS(RCC_CFGR) != CFGR_SW_HSI) {
    }
    RCC_CFGR = 0u; /* reset value: SW HSI, AHB/APB /1, no MCO (safe at 16 MHz) */
    RCC_CIR = 0u;  /* no clock interrupts (a bootloader may have left some enabled) */
    RCC_CR &= ~(CR_PLLON | CR_PLLI2SON | CR_CSSON);
    while (RCC_CR & (CR_PLLRDY | CR_PLLI2SRDY)) {
    }

    RCC_APB1ENR |= 1u << 28; /* PWR clock */
    (void)RCC_APB1ENR;       /* the write takes effect before the first PWR access (RM0383 6.3.12: 2 cycles) */
    PWR_CR = (PWR_CR & ~(3u << 14)) | PWR_VOS_SCALE1; /* with the PLL off; it applies once the PLL runs */

    if (!(RCC_CR & CR_HSERDY)) {
        RCC_CR &= ~CR_HSEON;
        RCC_CR &= ~CR_HSEBYP; /* a crystal, not an external clock (HSEBYP is writable only with HSE off) */
        RCC_CR |= CR_HSEON;
        uint32_t n = 0; /* bounded: about 0.1 s at 16 MHz; a missing crystal falls back to HSI */
        while (!(RCC_CR & CR_HSERDY) && n < 500000u) {
            n++;
        }
    }
    uint32_t hse_ok = (RCC_CR >> 17) & 1u;
    if (!hse_ok) {
        RCC_CR &= ~CR_HSEON;
    }
    uint32_t m = hse_ok ? 25u : 16u;
    RCC_PLLCFGR = m | (192u << 6) | (0u << 16) /* P = 2 */ | (hse_ok << 22) | (4u << 24);
    RCC_CR |= CR_PLLON;
    while (!(RCC_CR & CR_PLLRDY)) {
    }
    for (uint32_t n = 0; !(PWR_CSR & PWR_VOSRDY) && n < 100000u; n++) {
    }

    /* wait states before the clock goes up (RM0383 3.4.1); the ART caches reset while disabled (3.4.2) */
    FLASH_ACR = ACR_LATENCY_3WS;
    FLASH_ACR = ACR_LATENCY_3WS | ACR_ICRST | ACR_DCRST;
    FLASH_ACR = ACR_LATENCY_3WS;
    FLASH_ACR = ACR_LATENCY_3WS | ACR_PRFTEN | ACR_ICEN | ACR_DCEN;
    while ((FLASH_ACR & 0xFu) != ACR_LATENCY_3WS) {
    }
    RCC_CFGR = (4u << 10) /* APB1 /2 */ | (0u << 13) /* APB2 /1 */ | CFGR_SW_HSI;
    RCC_CFGR = (4u << 10) | (0u << 13) | CFGR_SW_PLL;
    while (CFGR_SWS(RCC_CFGR) != CFGR_SW_PLL) {
    }
}

/* The peripherals this board uses, back to their reset state and the only ones clocked (after a bootloader:
 * its USART1, I2C1 or USB may still be configured and raising interrupts). */
static void peripherals_reset(void)
{
    RCC_AHB1RSTR = (1u << 0) | (1u << 1); /* GPIOA, GPIOB */
    RCC_AHB1RSTR = 0u;
    RCC_AHB2RSTR = 1u << 7; /* USB OTG FS (the DFU bootloader's) */
    RCC_AHB2RSTR = 0u;
    RCC_APB1RSTR = (1u << 0) | (1u << 21); /* TIM2, I2C1 */
    RCC_APB1RSTR = 0u;
    RCC_APB2RSTR = (1u << 4) | (1u << 14); /* USART1, SYSCFG */
    RCC_APB2RSTR = 0u;
    RCC_AHB1ENR = (1u << 0) | (1u << 1);                /* GPIOA, GPIOB */
    RCC_AHB2ENR = 0u;
    RCC_APB1ENR = (1u << 0) | (1u << 21) | (1u << 28);  /* TIM2, I2C1, PWR */
    RCC_APB2ENR = (1u << 4) | (1u << 14);               /* USART1, SYSCFG */
    (void)RCC_APB2ENR;
}

/* A pin to alternate function af: the function, output type, speed and pull first, the mode last, so the pin never
 * drives the line as another function (AF0) or push-pull for a moment (a glitch on SCL/SDA or TX). */
static void gpio_af(uint32_t base, unsigned pin, unsigned af, int open_drain_pullup)
{
    if (pin < 8u) {
        GPIO_AFRL(base) = (GPIO_AFRL(base) & ~(0xFu << (4u * pin))) | ((uint32_t)af << (4u * pin));
    } else {
        unsigned p = pin - 8u;
        GPIO_AFRH(base) = (GPIO_AFRH(base) & ~(0xFu << (4u * p))) | ((uint32_t)af << (4u * p));
    }
    if (open_drain_pullup) {
        GPIO_OTYPER(base) |= 1u << pin;
        GPIO_PUPDR(base) = (GPIO_PUPDR(base) & ~(3u << (2u * pin))) | (1u << (2u * pin));
    }
    GPIO_OSPEEDR(base) |= 3u << (2u * pin);
    GPIO_MODER(base) = (GPIO_MODER(base) & ~(3u << (2u * pin))) | (2u << (2u * pin));
}

/* Frees a slave that holds SDA low (interrupted transfer): up to 9 SCL pulses as GPIO, then a STOP. */
static void i2c_bus_recover(void)
{
    const uint32_t b = GPIOB_BASE;
    GPIO_BSRR(b) = (1u << 6) | (1u << 7);
    GPIO_OTYPER(b) |= (1u << 6) | (1u << 7);
    GPIO_MODER(b) = (GPIO_MODER(b) & ~((3u << 12) | (3u << 14))) | (1u << 12) | (1u << 14);
    for (unsigned i = 0; i < 9u && !(GPIO_IDR(b) & (1u << 7)); i++) {
        GPIO_BSRR(b) = 1u << (6 + 16);
        uint32_t t0 = TIM2_CNT;
        while (TIM2_CNT - t0 < 5u) {
        }
        GPIO_BSRR(b) = 1u << 6;
        t0 = TIM2_CNT;
        while (TIM2_CNT - t0 < 5u) {
        }
    }
    GPIO_BSRR(b) = 1u << (7 + 16); /* STOP: SDA low -> high while SCL high */
    uint32_t t0 = TIM2_CNT;
    while (TIM2_CNT - t0 < 5u) {
    }
    GPIO_BSRR(b) = 1u << 7;
}

static void i2c_init(void)
{
    RCC_APB1RSTR |= 1u << 21;
    RCC_APB1RSTR &= ~(1u << 21);
    i2c_bus_recover();
    gpio_af(GPIOB_BASE, 6u, 4u, 1);
    gpio_af(GPIOB_BASE, 7u, 4u, 1);
    I2C_CR1 = 1u << 15; /* SWRST */
    I2C_CR1 = 0u;
    I2C_CR2 = APB1_HZ / 1000000u;
    I2C_CCR = (1u << 15) | (APB1_HZ / (3u * I2C_HZ)); /* fast mode, duty 2:1: Tlow = 2 Thigh */
    I2C_TRISE = (APB1_HZ / 1000000u) * 300u / 1000u + 1u;  /* 300 ns max rise time */
    I2C_CR1 = 1u; /* PE */
}

void hal_init(void)
{
    clock_init();
    peripherals_reset();

    TIM2_PSC = 2u * APB1_HZ / 1000000u - 1u; /* the APB1 timer clock is 2 x APB1 = 96 MHz */
    TIM2_ARR = 0xFFFFFFFFu;
    TIM2_EGR = 1u;
    TIM2_CNT = 0u;
    TIM2_CR1 = 1u;
    DEMCR |= 1u << 24;
    DWT_CYCCNT = 0u;
    DWT_CTRL |= 1u;

    uart_ring_init(g_txbuf, UART_TX_RING);
    gpio_af(GPIOA_BASE, 9u, 7u, 0);
    gpio_af(GPIOA_BASE, 10u, 7u, 0);
    GPIO_PUPDR(GPIOA_BASE) = (GPIO_PUPDR(GPIOA_BASE) & ~(3u << 20)) | (1u << 20); /* RX idle high */
    USART_BRR = (APB2_HZ + UART_BAUD / 2u) / UART_BAUD; /* oversampling 16: BRR = f / baud (104 -> 923 kBd) */
    USART_CR1 = (1u << 13) | (1u << 5) | (1u << 3) | (1u << 2);

    i2c_init();

    /* PA0 input with pull-down, EXTI0 on the rising edge (MPU-6050 INT: active high, push-pull). */
    GPIO_MODER(GPIOA_BASE) &= ~3u;
    GPIO_PUPDR(GPIOA_BASE) = (GPIO_PUPDR(GPIOA_BASE) & ~3u) | 2u;
    SYSCFG_EXTICR1 &= ~0xFu;
    EXTI_RTSR |= 1u;
    EXTI_PR = 1u;
    EXTI_IMR |= 1u;
    cm_nvic_enable(IRQ_EXTI0);
    cm_nvic_enable(IRQ_USART1);
    cm_nvic_enable(IRQ_TIM2); /* hal_sleep_until's wake-up: TIM2 channel 1 compare (DIER.CC1IE while armed) */
}

/* ---- time ---- */
uint32_t hal_micros(void)
{
    return TIM2_CNT;
}

uint32_t hal_ticks(void)
{
    return DWT_CYCCNT;
}

uint32_t hal_ticks_hz(void)
{
    return CORE_HZ;
}

/* ---- wake-up timer of hal_sleep_until: TIM2 channel 1 in output-compare "frozen" mode (CCMR1 reset value:
 * no pin), CCR1 without preload, so CC1IF is set when CNT reaches the deadline ---- */
void board_wake_at(uint32_t deadline_us)
{
    TIM2_DIER &= ~TIM_CC1;
    TIM2_CCR1 = deadline_us;
    TIM2_SR = ~TIM_CC1; /* clear a stale match */
    TIM2_DIER |= TIM_CC1;
}

void board_wake_cancel(void)
{
    TIM2_DIER &= ~TIM_CC1;
    TIM2_SR = ~TIM_CC1;
}

void TIM2_Handler(void);
void TIM2_Handler(void)
{
    TIM2_SR = ~TIM_CC1; /* the wake-up itself is all it is for */
    TIM2_DIER &= ~TIM_CC1;
}

/* ---- data ready ---- */
void EXTI0_Handler(void);
void EXTI0_Handler(void)
{
    EXTI_PR = 1u;
    data_ready_signal(TIM2_CNT);
}


/* ---- UART ---- */
void board_uart_tx_start(void)
{
    USART_CR1 |= 1u << 7; /* TXEIE: the interrupt drains the ring */
}

bool board_uart_tx_drained(void)
{
    return (USART_SR & (1u << 6)) != 0u; /* TC */
}

void USART1_Handler(void);
void USART1_Handler(void)
{
    uint32_t sr = USART_SR;
    if (sr & ((1u << 5) | (1u << 3))) {
        uint8_t b = (uint8_t)USART_DR; /* reading SR then DR also clears ORE */
        if (sr & (1u << 3)) {
            uart_ring_rx_lost();
        }
        if (sr & (1u << 5)) {
            uart_ring_rx_byte(b);
        }
    }
    if ((USART_CR1 & (1u << 7)) && (sr & (1u << 7))) {
        int b = uart_ring_tx_next();
        if (b >= 0) {
            USART_DR = (uint32_t)b;
        } else {
            USART_CR1 &= ~(1u << 7);
        }
    }
}

/* ---- I2C1 master, polled; every wait is bounded by the caller's timeout ---- */
#define SR1_SB (1u << 0)
#define SR1_ADDR (1u << 1)
#define SR1_BTF (1u << 2)
#define SR1_RXNE (1u << 6)
#define SR1_TXE (1u << 7)
#define SR1_ERR ((1u << 8) | (1u << 9) | (1u << 10))

static hal_status_t i2c_fail(hal_status_t st)
{
    I2C_CR1 |= 1u << 9; /* STOP */
    if (st == HAL_ERR_NACK) {
        I2C_SR1 = ~(1u << 10) & 0xFFFFu; /* clear AF */
    } else {
        i2c_init(); /* timeout / bus error / arbitration lost: reset the peripheral and free the bus */
    }
    return st;
}

static hal_status_t i2c_wait(uint32_t flag, uint32_t t0, uint32_t timeout_us)
{
    for (;;) {
        uint32_t sr = I2C_SR1;
        if (sr & (1u << 10)) {
            return HAL_ERR_NACK;
        }
        if (sr & ((1u << 8) | (1u << 9))) {
            return HAL_ERR_BUS;
        }
        if (sr & flag) {
            return HAL_OK;
        }
        if (TIM2_CNT - t0 > timeout_us) {
            return HAL_ERR_TIMEOUT;
        }
    }
}

static hal_status_t i2c_start(uint8_t addr_rw, uint32_t t0, uint32_t timeout_us)
{
    I2C_CR1 |= 1u << 8;
    hal_status_t st = i2c_wait(SR1_SB, t0, timeout_us);
    if (st != HAL_OK) {
        return st;
    }
    I2C_DR = addr_rw;
    return i2c_wait(SR1_ADDR, t0, timeout_us);
}

static hal_status_t i2c_send(const uint8_t *data, size_t len, uint32_t t0, uint32_t timeout_us)
{
    (void)I2C_SR2; /* clears ADDR */
    for (size_t i = 0; i < len; i++) {
        hal_status_t st = i2c_wait(SR1_TXE, t0, timeout_us);
        if (st != HAL_OK) {
            return st;
        }
        I2C_DR = data[i];
    }
    return i2c_wait(SR1_BTF, t0, timeout_us);
}

static hal_status_t i2c_wait_idle(uint32_t t0, uint32_t timeout_us)
{
    while (I2C_SR2 & 2u) {
        if (TIM2_CNT - t0 > timeout_us) {
            return HAL_ERR_TIMEOUT;
        }
    }
    return HAL_OK;
}

hal_status_t hal_i2c_write(uint8_t addr7, const uint8_t *data, size_t len, uint32_t timeout_us)
{
    if (len == 0u || len > HAL_I2C_MAX_LEN) {
        return HAL_ERR_ARG;
    }
    uint32_t t0 = TIM2_CNT;
    hal_status_t st = i2c_wait_idle(t0, timeout_us);
    if (st == HAL_OK) {
        st = i2c_start((uint8_t)(addr7 << 1), t0, timeout_us);
    }
    if (st == HAL_OK) {
        st = i2c_send(data, len, t0, timeout_us);
    }
    if (st != HAL_OK) {
        return i2c_fail(st);
    }
    I2C_CR1 |= 1u << 9;
    return HAL_OK;
}

/* Reception follows RM0383 27.3.3 (the N = 1, N = 2 and N > 2 endings differ). */
static hal_status_t i2c_receive(uint8_t *out, size_t n, uint32_t t0, uint32_t timeout_us)
{
    hal_status_t st;
    if (n == 1u) {
        I2C_CR1 &= ~(1u << 10);
        (void)I2C_SR2;
        I2C_CR1 |= 1u << 9;
        if ((st = i2c_wait(SR1_RXNE, t0, timeout_us)) != HAL_OK) {
            return st;
        }
        out[0] = (uint8_t)I2C_DR;
        return HAL_OK;
    }
    if (n == 2u) {
        I2C_CR1 &= ~(1u << 10);
        (void)I2C_SR2;
        if ((st = i2c_wait(SR1_BTF, t0, timeout_us)) != HAL_OK) {
            return st;
        }
        I2C_CR1 |= 1u << 9;
        out[0] = (uint8_t)I2C_DR;
        out[1] = (uint8_t)I2C_DR;
        I2C_CR1 &= ~(1u << 11);
        return HAL_OK;
    }
    (void)I2C_SR2;
    size_t i = 0;
    while (n - i > 3u) {
        if ((st = i2c_wait(SR1_RXNE, t0, timeout_us)) != HAL_OK) {
            return st;
        }
        out[i++] = (uint8_t)I2C_DR;
    }
    if ((st = i2c_wait(SR1_BTF, t0, timeout_us)) != HAL_OK) { /* N-2 in DR, N-1 in the shift register */
        return st;
    }
    I2C_CR1 &= ~(1u << 10);
    out[i++] = (uint8_t)I2C_DR;
    if ((st = i2c_wait(SR1_BTF, t0, timeout_us)) != HAL_OK) {
        return st;
    }
    I2C_CR1 |= 1u << 9;
    out[i++] = (uint8_t)I2C_DR;
    out[i] = (uint8_t)I2C_DR;
    return HAL_OK;
}

hal_status_t hal_i2c_write_read(uint8_t addr7, const uint8_t *wdata, size_t wlen, uint8_t *rdata, size_t rlen,
                                uint32_t timeout_us)
{
    if (wlen == 0u || wlen > HAL_I2C_MAX_LEN || rlen == 0u || rlen > HAL_I2C_MAX_LEN) {
        return HAL_ERR_ARG;
    }
    uint32_t t0 = TIM2_CNT;
    hal_status_t st = i2c_wait_idle(t0, timeout_us);
    if (st == HAL_OK) {
        st = i2c_start((uint8_t)(addr7 << 1), t0, timeout_us);
    }
    if (st == HAL_OK) {
        st = i2c_send(wdata, wlen, t0, timeout_us);
    }
    if (st == HAL_OK) {
        I2C_CR1 |= 1u << 10; /* ACK */
        if (rlen == 2u) {
            I2C_CR1 |= 1u << 11; /* POS: NACK goes to the second byte */
        }
        st = i2c_start((uint8_t)((addr7 << 1) | 1u), t0, timeout_us);
    }
    if (st == HAL_OK) {
        st = i2c_receive(rdata, rlen, t0, timeout_us);
    }
    if (st != HAL_OK) {
        I2C_CR1 &= ~(1u << 11);
        return i2c_fail(st);
    }
    return HAL_OK;
}

/* ---- lifetime (critical section and reset: boards/common/hal_cortexm.c) ---- */
/* A real board has no host to report to: exit means reset (fault handlers land here too). */
void hal_exit(uint32_t code)
{
    (void)code;
    cm_system_reset();
}
