/* The STM32G474 board layer: fixed addresses (RM0440 2.2.2, memory map), clocks, the CAN
 * pins, the joint timer, the watchdogs and the cycle counter. Only this file and board.c
 * know absolute peripheral addresses; the drivers get pointers from here.
 *
 * Board assumptions (NUCLEO-G474RE-like; override with -D at build time):
 *   HSE crystal HDC_G4_HSE_HZ (24 MHz on the NUCLEO-G474RE), HSI16 fallback if it does not
 *   start; FDCAN1 on PA11 (RX) / PA12 (TX), alternate function 9. */
#ifndef HDC_G4_BOARD_H
#define HDC_G4_BOARD_H

#include <stdbool.h>
#include <stdint.h>

#include "g4_regs.h"

#ifndef HDC_G4_HSE_HZ
#define HDC_G4_HSE_HZ 24000000UL
#endif

#define HDC_G4_SYSCLK_HZ 170000000UL  /* SYSCLK = HCLK = PCLK1 = PCLK2 */
#define HDC_G4_FDCAN_KERNEL_HZ HDC_G4_SYSCLK_HZ /* FDCANSEL = PCLK1 */

/* Peripheral base addresses, RM0440 2.2.2 table 4 */
#define HDC_G4_TIM6_ADDR 0x40001000UL
#define HDC_G4_WWDG_ADDR 0x40002C00UL
#define HDC_G4_IWDG_ADDR 0x40003000UL
#define HDC_G4_FDCAN1_ADDR 0x40006400UL
#define HDC_G4_PWR_ADDR 0x40007000UL
#define HDC_G4_SRAMCAN_ADDR 0x4000A400UL   /* FDCAN1's message RAM is the first 0x350 bytes */
#define HDC_G4_RCC_ADDR 0x40021000UL
#define HDC_G4_FLASH_REGS_ADDR 0x40022000UL
#define HDC_G4_GPIOA_ADDR 0x48000000UL
#define HDC_G4_FLASH_ADDR 0x08000000UL      /* main flash, RM0440 2.4 */
#define HDC_G4_TAMP_ADDR 0x40002400UL       /* tamper and backup registers */
#define HDC_G4_RNG_ADDR 0x50060800UL        /* AHB2 */
#define HDC_G4_UID_ADDR 0x1FFF7590UL        /* 96-bit unique device id (RM0440, device electronic signature) */

/* The parameter store: the last 8 KiB of flash, kept out of every image by sections.ld */
#define HDC_G4_STORE_OFFSET 0x7E000UL
#define HDC_G4_STORE_SIZE 0x2000UL

/* Interrupt numbers (position in the vector table after the 16 system entries), RM0440
 * 14.3 table 97 */
enum {
    HDC_G4_IRQ_FDCAN1_IT0 = 21,
    HDC_G4_IRQ_FDCAN1_IT1 = 22,
    HDC_G4_IRQ_TIM6_DAC = 54,
    HDC_G4_IRQ_COUNT = 102
};

typedef enum {
    HDC_G4_CLOCK_HSE = 0,   /* PLL from the crystal: CAN timing within tolerance */
    HDC_G4_CLOCK_HSI16 = 1  /* HSE failed: PLL from HSI16 (+-1 %), CAN at 1 Mbit/s marginal */
} hdc_g4_clock_source;

hdc_g4_fdcan_regs *hdc_g4_fdcan1(void);
volatile uint32_t *hdc_g4_fdcan1_ram(void);
hdc_g4_flash_regs *hdc_g4_flash_regs_block(void);
hdc_g4_wwdg_regs *hdc_g4_wwdg_block(void);
volatile uint32_t *hdc_g4_store_region(void);
volatile uint32_t *hdc_g4_flash_array(void);  /* the whole 512 KiB, from 0x08000000 */
hdc_g4_tamp_regs *hdc_g4_tamp_block(void);
hdc_g4_pwr_regs *hdc_g4_pwr_block(void);
hdc_g4_rcc_regs *hdc_g4_rcc_block(void);
hdc_g4_rng_regs *hdc_g4_rng_block(void);

/* SYSCLK 170 MHz: flash 4 wait states, range 1 boost mode, PLL (M, N = 85, R = 2). */
hdc_g4_clock_source hdc_g4_clock_init(void);

/* FDCAN1 kernel clock (PCLK1), bus clock, PA11/PA12 as FDCAN1_RX/TX. */
void hdc_g4_can_board_init(void);

/* TIM6 update interrupt every period_us (1..65535 us); false if out of range. */
bool hdc_g4_joint_timer_start(uint32_t period_us);
void hdc_g4_joint_timer_restart(void); /* counter back to 0: the next update one period on */
void hdc_g4_joint_timer_ack(void);     /* in the TIM6 ISR: clear UIF */

/* IWDG from the LSI (~32 kHz), timeout_ms 2..4095; frozen while a debugger halts the core. */
bool hdc_g4_watchdog_start(uint32_t timeout_ms);
void hdc_g4_watchdog_feed(void);
/* RCC_CSR.IWDGRSTF or WWDGRSTF of this boot (the flags are then cleared) */
bool hdc_g4_reset_by_watchdog(void);

/* The window watchdog's bus clock (RCC_APB1ENR1.WWDGEN) and its freeze while a debugger
 * halts the core (DBGMCU); the WWDG itself is started by wwdg.c. */
void hdc_g4_wwdg_board_init(void);

/* DWT cycle counter (SYSCLK cycles), ARMv7-M C1.8 */
void hdc_g4_cycle_counter_init(void);
uint32_t hdc_g4_cycles(void);

void hdc_g4_irq_enable(uint32_t irq, uint32_t priority);

/* A fault, an unexpected interrupt, a failed start (both images): interrupts off (PRIMASK),
 * off the bus at once (FDCAN1 CCCR.INIT: a faulted drive goes silent), stop; the IWDG (when
 * running) then resets the part. Does not return. */
void hdc_g4_default_handler(void);

/* The NMI vector of both images: an ECC double error of g4_flash.h's ECC-safe load returns
 * to it with the error flagged (hdc_g4_flash_ecc_nmi); any other NMI is a default_handler
 * stop. The entry picks the stacked frame (MSP or PSP) and calls hdc_g4_flash_nmi. */
void hdc_g4_nmi_handler(void);
void hdc_g4_flash_nmi(uint32_t *frame);

/* The RNG's kernel clock (HSI48, RCC_CCIPR.CLK48SEL = 00) and bus clock. False if HSI48 did
 * not start. */
bool hdc_g4_rng_board_init(void);

/* The 96-bit unique device id, little-endian words as read (DID F18C, the seed). */
void hdc_g4_device_uid(uint8_t out[12]);

/* System reset (SCB_AIRCR.SYSRESETREQ, ARMv7-M B3.2.6): the part restarts at the bootloader's
 * vector table; the TAMP backup registers keep the mailbox. Does not return. */
void hdc_g4_system_reset(void);

#endif
