/* Reset and vector table of the STM32G474 bootloader (Cortex-M4F), in C. The core starts
 * here after every reset: its table is at 0x08000000 (boot.ld).
 *
 * The reset handler's first job is reset-then-jump (design 3.2): if the mailbox says "boot
 * slot X" (left by this bootloader just before the reset that brought us here) it loads
 * MSP and PC from slot X + 0x200, points VTOR there and jumps, before .data, .bss or any
 * clock is set up; the application then starts from the part's reset state (boot_port.h
 * lists the three registers touched and put back). The FPU is granted around that check
 * (the compiler may use VFP registers in it) and taken back before the jump.
 *
 * Otherwise: the FPU, .data, .bss, VTOR at this table, and the bootloader's main. Every
 * vector it does not use goes to hdc_g4_default_handler: off the bus, stop; the IWDG then
 * resets the part (into this bootloader again). */
#include <stdbool.h>
#include <stdint.h>

#include "board.h"
#include "boot_main.h"
#include "boot_port.h"
#include "g4_mailbox.h"
#include "startup.h"

void hdc_g4_boot_reset_handler(void);

#define D1 hdc_g4_default_handler
#define D2 D1, D1
#define D5 D2, D2, D1
#define D10 D5, D5

/* Named by sections.ld only (KEEP(*(.vectors))): its one declaration is here. */
extern const hdc_g4_vector_table hdc_g4_boot_vectors;

__attribute__((section(".vectors"), used))
const hdc_g4_vector_table hdc_g4_boot_vectors = {
    __hdc_stack_top,
    {
        hdc_g4_boot_reset_handler, /* Reset */
        hdc_g4_nmi_handler,        /* NMI: a flash ECC double error of the ECC-safe load */
        D1,                        /* HardFault */
        D1,                        /* MemManage */
        D1,                        /* BusFault */
        D1,                        /* UsageFault */
        0, 0, 0, 0,                /* reserved */
        D1,                        /* SVCall */
        D1,                        /* DebugMon */
        0,                         /* reserved */
        D1,                        /* PendSV */
        D1                         /* SysTick (not used) */
    },
    {
        D10, D10, D1,                   /* 0..20 */
        hdc_g4_boot_fdcan1_it0_handler, /* 21 FDCAN1_IT0: the UDS frames into the ring */
        D1,                             /* 22 FDCAN1_IT1 (line 1 not enabled) */
        D10, D10, D10, D1,              /* 23..53 */
        D1,                             /* 54 TIM6_DAC (not used by the bootloader) */
        D10, D10, D10, D10, D5, D2      /* 55..101 */
    }
};

/* The jump itself: VTOR, then MSP and the branch in one asm statement, so that nothing uses
 * the old stack in between. Does not return. */
static void jump_to(const hdc_g4_jump *j)
{
    HDC_G4_SCB_CPACR &= ~HDC_G4_CPACR_CP10_CP11; /* the reset value: the application grants it */
    HDC_G4_SCB_VTOR = j->vtor;
    __asm__ volatile("dsb\n\tisb\n\tmsr msp, %0\n\tbx %1" : : "r"(j->msp), "r"(j->pc) : "memory");
    for (;;) {
    }
}

void hdc_g4_boot_reset_handler(void)
{
    hdc_g4_backup backup;
    hdc_g4_jump jump;
    hdc_g4_mailbox_command cmd;
    bool jump_ok = false;
    hdc_g4_grant_fpu();
    /* no .data, no .bss yet: only locals and constants from here to the jump */
    backup.tamp = hdc_g4_tamp_block();
    backup.pwr = hdc_g4_pwr_block();
    backup.rcc = hdc_g4_rcc_block();
    cmd = hdc_g4_boot_at_reset(&backup, hdc_g4_flash_array(), &jump, &jump_ok);
    if (jump_ok) {
        jump_to(&jump);
    }
    hdc_g4_start_c_runtime();
    hdc_g4_boot_main(cmd == HDC_G4_MAILBOX_PROGRAMMING);
    hdc_g4_default_handler();
}
