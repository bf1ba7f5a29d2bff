/* STM32G474 board layer. See board.h. */
#include "board.h"

#include "g4_flash.h"
#include "g4_mmio.h"

#define RCC ((hdc_g4_rcc_regs *)HDC_G4_RCC_ADDR)
#define PWR ((hdc_g4_pwr_regs *)HDC_G4_PWR_ADDR)
#define FLASHR ((hdc_g4_flash_regs *)HDC_G4_FLASH_REGS_ADDR)
#define GPIOA ((hdc_g4_gpio_regs *)HDC_G4_GPIOA_ADDR)
#define TIM6 ((hdc_g4_basic_timer_regs *)HDC_G4_TIM6_ADDR)
#define IWDG ((hdc_g4_iwdg_regs *)HDC_G4_IWDG_ADDR)
#define WWDG ((hdc_g4_wwdg_regs *)HDC_G4_WWDG_ADDR)
#define FDCAN1 ((hdc_g4_fdcan_regs *)HDC_G4_FDCAN1_ADDR)

/* Cortex-M4 system control space, ARMv7-M architecture reference manual B3.2 / C1.8 */
#define NVIC_ISER ((volatile uint32_t *)0xE000E100UL)
#define NVIC_IPR ((volatile uint8_t *)0xE000E400UL)
#define SCB_DEMCR (*(volatile uint32_t *)0xE000EDFCUL)
#define SCB_AIRCR (*(volatile uint32_t *)0xE000ED0CUL)
#define AIRCR_VECTKEY (0x05FAUL << 16)
#define AIRCR_PRIGROUP_MASK (0x7UL << 8)
#define AIRCR_SYSRESETREQ (1UL << 2)
#define DWT_CTRL (*(volatile uint32_t *)0xE0001000UL)
#define DWT_CYCCNT (*(volatile uint32_t *)0xE0001004UL)
#define DEMCR_TRCENA (1UL << 24)
#define DWT_CTRL_CYCCNTENA (1UL << 0)
/* DBGMCU_APB1FZR1 (RM0440 chapter 47, debug support): stop the watchdogs and TIM6 while
 * halted */
#define DBGMCU_APB1FZR1 (*(volatile uint32_t *)0xE0042008UL)
#define DBG_TIM6_STOP (1UL << 4)
#define DBG_WWDG_STOP (1UL << 11)
#define DBG_IWDG_STOP (1UL << 12)

#define WAIT_POLLS 1000000UL
#define NVIC_PRIO_BITS 4U  /* the G4 implements 4 priority bits, RM0440 14.1 */

/* PLL: VCO input 4 MHz (2.66..16 allowed), VCO = 4 MHz x 85 = 340 MHz (96..344), R = 2,
 * RM0440 7.2.4 and 7.4.4 */
#define PLL_INPUT_HZ 4000000UL
#define PLL_N 85UL
typedef char hdc_g4_hse_divides_to_4mhz[((HDC_G4_HSE_HZ % PLL_INPUT_HZ) == 0UL &&
                                         HDC_G4_HSE_HZ / PLL_INPUT_HZ >= 1UL &&
                                         HDC_G4_HSE_HZ / PLL_INPUT_HZ <= 16UL) ? 1 : -1];

hdc_g4_fdcan_regs *hdc_g4_fdcan1(void) { return FDCAN1; }
volatile uint32_t *hdc_g4_fdcan1_ram(void) { return (volatile uint32_t *)HDC_G4_SRAMCAN_ADDR; }
hdc_g4_flash_regs *hdc_g4_flash_regs_block(void) { return FLASHR; }
hdc_g4_wwdg_regs *hdc_g4_wwdg_block(void) { return WWDG; }
volatile uint32_t *hdc_g4_store_region(void)
{
    return (volatile uint32_t *)(HDC_G4_FLASH_ADDR + HDC_G4_STORE_OFFSET);
}
volatile uint32_t *hdc_g4_flash_array(void) { return (volatile uint32_t *)HDC_G4_FLASH_ADDR; }
hdc_g4_tamp_regs *hdc_g4_tamp_block(void) { return (hdc_g4_tamp_regs *)HDC_G4_TAMP_ADDR; }
hdc_g4_pwr_regs *hdc_g4_pwr_block(void) { return PWR; }
hdc_g4_rcc_regs *hdc_g4_rcc_block(void) { return RCC; }
hdc_g4_rng_regs *hdc_g4_rng_block(void) { return (hdc_g4_rng_regs *)HDC_G4_RNG_ADDR; }

static bool wait_set(const volatile uint32_t *reg, uint32_t mask, uint32_t want)
{
    uint32_t n;
    for (n = 0U; n < WAIT_POLLS; ++n) {
        if ((*reg & mask) == want) {
            return true;
        }
    }
    return false;
}

static void short_delay(uint32_t loops)
{
    volatile uint32_t n;
    for (n = 0U; n < loops; ++n) {
    }
}

hdc_g4_clock_source hdc_g4_clock_init(void)
{
    hdc_g4_clock_source source = HDC_G4_CLOCK_HSE;
    uint32_t m;
    uint32_t src;

    RCC->APB1ENR1 |= HDC_RCC_APB1ENR1_PWREN;
    (void)RCC->APB1ENR1; /* the write reaches the bus before PWR is touched */

    /* RM0440 6.1.5, from range 1 normal to range 1 boost: HCLK / 2 before raising SYSCLK,
     * R1MODE = 0, then the wait states, then the switch, then 1 us later HCLK / 1 */
    RCC->CFGR = (RCC->CFGR & ~HDC_RCC_CFGR_HPRE_MASK) | HDC_RCC_CFGR_HPRE_DIV2;
    PWR->CR5 &= ~HDC_PWR_CR5_R1MODE;
    (void)wait_set(&PWR->SR2, HDC_PWR_SR2_VOSF, 0U);

    /* RM0440 3.3.3 table 9: range 1 boost, 136..170 MHz: 4 wait states; read back before
     * the frequency goes up. Prefetch and both caches on. */
    FLASHR->ACR = (FLASHR->ACR & ~HDC_FLASH_ACR_LATENCY_MASK) | 4UL | HDC_FLASH_ACR_PRFTEN |
                  HDC_FLASH_ACR_ICEN | HDC_FLASH_ACR_DCEN;
    (void)wait_set(&FLASHR->ACR, HDC_FLASH_ACR_LATENCY_MASK, 4UL);

    /* HSE (the CAN needs a crystal's accuracy at 1 Mbit/s); HSI16 if it does not start */
    RCC->CR |= HDC_RCC_CR_HSEON;
    if (wait_set(&RCC->CR, HDC_RCC_CR_HSERDY, HDC_RCC_CR_HSERDY)) {
        m = HDC_G4_HSE_HZ / PLL_INPUT_HZ;
        src = (uint32_t)HDC_RCC_PLLCFGR_SRC_HSE;
    } else {
        RCC->CR &= ~HDC_RCC_CR_HSEON;
        source = HDC_G4_CLOCK_HSI16;
        m = 16000000UL / PLL_INPUT_HZ;
        src = (uint32_t)HDC_RCC_PLLCFGR_SRC_HSI16;
    }
    /* The PLL is off after reset (RCC registers reset with the core); PLLR = /2 */
    RCC->PLLCFGR = src | ((m - 1UL) << HDC_RCC_PLLCFGR_PLLM_POS) |
                   (PLL_N << HDC_RCC_PLLCFGR_PLLN_POS) | HDC_RCC_PLLCFGR_PLLREN |
                   (0UL << HDC_RCC_PLLCFGR_PLLR_POS);
    RCC->CR |= HDC_RCC_CR_PLLON;
    (void)wait_set(&RCC->CR, HDC_RCC_CR_PLLRDY, HDC_RCC_CR_PLLRDY);

    /* APB1 and APB2 undivided (their reset value), SYSCLK from the PLL */
    RCC->CFGR = (RCC->CFGR & ~(HDC_RCC_CFGR_SW_MASK | HDC_RCC_CFGR_PPRE1_MASK |
                               HDC_RCC_CFGR_PPRE2_MASK)) | HDC_RCC_CFGR_SW_PLL;
    (void)wait_set(&RCC->CFGR, HDC_RCC_CFGR_SW_MASK << HDC_RCC_CFGR_SWS_POS,
                   HDC_RCC_CFGR_SW_PLL << HDC_RCC_CFGR_SWS_POS);
    short_delay(200U); /* >= 1 us at 85 MHz HCLK */
    RCC->CFGR &= ~HDC_RCC_CFGR_HPRE_MASK;
    return source;
}

void hdc_g4_can_board_init(void)
{
    /* FDCAN kernel clock = PCLK1 (170 MHz), RM0440 7.4.26; bus clock, 7.4.17 */
    RCC->CCIPR = (RCC->CCIPR & ~HDC_RCC_CCIPR_FDCANSEL_MASK) | HDC_RCC_CCIPR_FDCANSEL_PCLK1;
    RCC->APB1ENR1 |= HDC_RCC_APB1ENR1_FDCANEN;
    RCC->AHB2ENR |= HDC_RCC_AHB2ENR_GPIOAEN;
    (void)RCC->AHB2ENR;
    /* PA11 = FDCAN1_RX, PA12 = FDCAN1_TX: alternate function 9 (datasheet DS12288 table 13),
     * RM0440 9.4: MODER 10 = AF, AFRH 4 bits per pin, high speed, pull-up on RX so that an
     * unconnected transceiver reads recessive */
    GPIOA->AFR[1] = (GPIOA->AFR[1] & ~((0xFUL << 12) | (0xFUL << 16))) | (9UL << 12) | (9UL << 16);
    GPIOA->OSPEEDR = (GPIOA->OSPEEDR & ~((3UL << 22) | (3UL << 24))) | (2UL << 22) | (2UL << 24);
    GPIOA->PUPDR = (GPIOA->PUPDR & ~((3UL << 22) | (3UL << 24))) | (1UL << 22);
    GPIOA->MODER = (GPIOA->MODER & ~((3UL << 22) | (3UL << 24))) | (2UL << 22) | (2UL << 24);
}

bool hdc_g4_joint_timer_start(uint32_t period_us)
{
    if ((period_us == 0U) || (period_us > 65535U)) {
        return false;
    }
    RCC->APB1ENR1 |= HDC_RCC_APB1ENR1_TIM6EN;
    (void)RCC->APB1ENR1;
    DBGMCU_APB1FZR1 |= DBG_TIM6_STOP | DBG_IWDG_STOP;
    /* TIM6 clock = PCLK1 (APB1 undivided, RM0440 7.2.16): 170 MHz / 170 = 1 MHz */
    TIM6->CR1 = HDC_TIM_CR1_URS; /* only overflow raises UIF, not the UG of a restart */
    TIM6->PSC = (HDC_G4_SYSCLK_HZ / 1000000UL) - 1UL;
    TIM6->ARR = period_us - 1U;
    TIM6->EGR = HDC_TIM_EGR_UG; /* load PSC and ARR now */
    TIM6->SR = 0U;
    TIM6->DIER = HDC_TIM_DIER_UIE;
    TIM6->CR1 = HDC_TIM_CR1_URS | HDC_TIM_CR1_CEN;
    return true;
}

void hdc_g4_joint_timer_restart(void)
{
    TIM6->EGR = HDC_TIM_EGR_UG; /* counter and prescaler to 0; URS keeps UIF clear */
}

void hdc_g4_joint_timer_ack(void)
{
    TIM6->SR = (uint32_t)~HDC_TIM_SR_UIF; /* rc_w0: 0 clears UIF, 1 leaves other flags */
}

bool hdc_g4_watchdog_start(uint32_t timeout_ms)
{
    uint32_t n;
    if ((timeout_ms < 2U) || (timeout_ms > 4095U)) {
        return false;
    }
    /* RM0440 41.3.2: start (also starts the LSI), unlock PR/RLR, prescaler /32 (LSI 32 kHz
     * -> ~1 ms per count), reload, wait for the update to land, refresh */
    IWDG->KR = HDC_IWDG_KEY_START;
    IWDG->KR = HDC_IWDG_KEY_UNLOCK;
    IWDG->PR = 3U;
    IWDG->RLR = timeout_ms;
    for (n = 0U; n < WAIT_POLLS && IWDG->SR != 0U; ++n) {
    }
    IWDG->KR = HDC_IWDG_KEY_REFRESH;
    return IWDG->SR == 0U;
}

void hdc_g4_watchdog_feed(void)
{
    IWDG->KR = HDC_IWDG_KEY_REFRESH;
}

bool hdc_g4_reset_by_watchdog(void)
{
    const bool by_watchdog = (RCC->CSR & (HDC_RCC_CSR_IWDGRSTF | HDC_RCC_CSR_WWDGRSTF)) != 0U;
    RCC->CSR |= HDC_RCC_CSR_RMVF;
    return by_watchdog;
}

void hdc_g4_wwdg_board_init(void)
{
    /* RM0440 7.4.17 (APB1ENR1.WWDGEN); the WWDG counts PCLK1 (43.3.4) */
    RCC->APB1ENR1 |= HDC_RCC_APB1ENR1_WWDGEN;
    (void)RCC->APB1ENR1; /* the clock is on before the first WWDG access */
    DBGMCU_APB1FZR1 |= DBG_WWDG_STOP;
}

void hdc_g4_cycle_counter_init(void)
{
    SCB_DEMCR |= DEMCR_TRCENA;
    DWT_CYCCNT = 0U;
    DWT_CTRL |= DWT_CTRL_CYCCNTENA;
}

uint32_t hdc_g4_cycles(void)
{
    return DWT_CYCCNT;
}

void hdc_g4_irq_enable(uint32_t irq, uint32_t priority)
{
    if (irq >= (uint32_t)HDC_G4_IRQ_COUNT) {
        return;
    }
    NVIC_IPR[irq] = (uint8_t)((priority & 0xFU) << (8U - NVIC_PRIO_BITS));
    NVIC_ISER[irq / 32U] = (uint32_t)1U << (irq % 32U);
}

static void irq_disable_all(void)
{
    __asm__ volatile("cpsid i" ::: "memory");
}

static void can_silence(void)
{
    FDCAN1->CCCR |= HDC_FDCAN_CCCR_INIT;
}

bool hdc_g4_rng_board_init(void)
{
    /* RM0440 7.2.5 (HSI48) and 7.4.26 (CLK48SEL = 00: HSI48, the reset value, kept) */
    RCC->CRRCR |= HDC_RCC_CRRCR_HSI48ON;
    if (!wait_set(&RCC->CRRCR, HDC_RCC_CRRCR_HSI48RDY, HDC_RCC_CRRCR_HSI48RDY)) {
        return false;
    }
    RCC->CCIPR &= ~HDC_RCC_CCIPR_CLK48SEL_MASK;
    RCC->AHB2ENR |= HDC_RCC_AHB2ENR_RNGEN;
    (void)RCC->AHB2ENR;
    return true;
}

void hdc_g4_device_uid(uint8_t out[12])
{
    const volatile uint32_t *uid = (const volatile uint32_t *)HDC_G4_UID_ADDR;
    uint32_t i;
    for (i = 0U; i < 12U; ++i) {
        out[i] = (uint8_t)(uid[i / 4U] >> (8U * (i % 4U)));
    }
}

void hdc_g4_system_reset(void)
{
    __asm__ volatile("dsb" ::: "memory"); /* every write before is done */
    SCB_AIRCR = AIRCR_VECTKEY | (SCB_AIRCR & AIRCR_PRIGROUP_MASK) | AIRCR_SYSRESETREQ;
    __asm__ volatile("dsb" ::: "memory");
    for (;;) {
    }
}

void hdc_g4_default_handler(void)
{
    irq_disable_all();
    can_silence();
    for (;;) {
    }
}

/* The NMI entry: r0 = the stacked frame (MSP or PSP, EXC_RETURN bit 2), then the C decision;
 * lr still holds EXC_RETURN, so its return is the exception return. */
__asm__(
    "    .pushsection .text.hdc_g4_nmi_handler,\"ax\",%progbits\n"
    "    .syntax unified\n"
    "    .thumb\n"
    "    .global hdc_g4_nmi_handler\n"
    "    .type hdc_g4_nmi_handler, %function\n"
    "    .thumb_func\n"
    "hdc_g4_nmi_handler:\n"
    "    tst lr, #4\n"
    "    ite eq\n"
    "    mrseq r0, msp\n"
    "    mrsne r0, psp\n"
    "    b hdc_g4_flash_nmi\n"
    "    .size hdc_g4_nmi_handler, . - hdc_g4_nmi_handler\n"
    "    .popsection\n");

void hdc_g4_flash_nmi(uint32_t *frame)
{
    if (!hdc_g4_flash_ecc_nmi(FLASHR, frame, (uint32_t)(uintptr_t)&hdc_g4_ecc_load_insn,
                              (uint32_t)(uintptr_t)&hdc_g4_ecc_load_end)) {
        hdc_g4_default_handler(); /* not ours: stop, the watchdog resets */
    }
}
