/* Reset and vector table of the STM32G474 drive application (Cortex-M4F), in C.
 *
 * The application is linked for a slot (slot_a.ld, slot_b.ld): the bootloader starts it by a
 * system reset and, first thing after it, loads MSP and PC from the slot's table (boot_startup.c),
 * so this reset handler sees the part in its reset state. It grants the FPU first (CPACR,
 * ARMv7-M B3.2.20): the core and the drive are built with -mfloat-abi=hard and the first VFP
 * instruction would fault otherwise. Then it copies .data from flash, zeroes .bss (symbols
 * from sections.ld), points VTOR at its own table (wherever this image was linked: slot
 * A + 0x200 or slot B + 0x200) and calls main. There is no C library start-up
 * (-nostartfiles): nothing here needs one.
 *
 * Every vector this image does not use goes to hdc_g4_default_handler: a fault or an
 * unexpected interrupt takes the node off the bus and stops; the independent watchdog
 * (started by main before the control loop) then resets the part. */
#include <stdint.h>

#include "board.h"
#include "startup.h"

#define D1 hdc_g4_default_handler
#define D2 D1, D1
#define D5 D2, D2, D1
#define D10 D5, D5

/* Named by sections.ld only (KEEP(*(.vectors))): its one declaration is here. */
extern const hdc_g4_vector_table hdc_g4_vectors;

__attribute__((section(".vectors"), used))
const hdc_g4_vector_table hdc_g4_vectors = {
    __hdc_stack_top,
    {
        hdc_g4_reset_handler, /* Reset */
        hdc_g4_nmi_handler,   /* NMI: a flash ECC double error of the ECC-safe load (g4_flash.h) */
        D1,                   /* HardFault */
        D1,                   /* MemManage */
        D1,                   /* BusFault (a stack overflow below CCM SRAM ends here) */
        D1,                   /* UsageFault */
        0, 0, 0, 0,           /* reserved */
        D1,                   /* SVCall */
        D1,                   /* DebugMon */
        0,                    /* reserved */
        D1,                   /* PendSV */
        D1                    /* SysTick (not used) */
    },
    {
        D10, D10, D1,               /* 0..20 */
        hdc_g4_fdcan1_it0_handler,  /* 21 FDCAN1_IT0 */
        D1,                         /* 22 FDCAN1_IT1 (line 1 not enabled) */
        D10, D10, D10, D1,          /* 23..53 */
        hdc_g4_tim6_handler,        /* 54 TIM6_DAC */
        D10, D10, D10, D10, D5, D2  /* 55..101 */
    }
};

void hdc_g4_reset_handler(void)
{
    hdc_g4_grant_fpu();
    hdc_g4_start_c_runtime();
    (void)main();
    hdc_g4_default_handler();
}
