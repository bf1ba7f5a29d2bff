/* Reset and vector table of the mps2-an386 test image (Cortex-M4F).
 *
 * The reset handler grants the FPU (CPACR) before anything else runs, because newlib and the
 * control core are built with -mfloat-abi=hard and the first VFP instruction would otherwise
 * fault (UsageFault NOCP). It then hands over to newlib's _mainCRTStartup, which sets up the
 * stack from semihosting's heap info, zeroes .bss, reads the command line and calls main. */
#include <stdint.h>

#include "m4_port.h"

/* From the linker script and newlib */
extern uint32_t __stack;
extern void _mainCRTStartup(void);

void hdc_m4_reset_handler(void);
void hdc_m4_fault_handler(void);

#define SCB_CPACR (*(volatile uint32_t *)0xE000ED88UL)

void hdc_m4_reset_handler(void)
{
    /* CP10 and CP11 (the FPU) full access, then make sure it is visible before any VFP code */
    SCB_CPACR |= (0xFUL << 20);
    __asm__ volatile("dsb\n\tisb" ::: "memory");
    _mainCRTStartup();
    for (;;) {
    }
}

/* Any fault ends the run with a message and a non-zero exit code, so that a test sees it at
 * once instead of timing out on a hung guest. */
void hdc_m4_fault_handler(void)
{
    hdc_m4_semihost_fault_exit();
}

/* The table as a struct, so that the stack pointer (an object address) and the handlers
 * (function addresses) keep their own types: no pointer casts in ISO C. */
typedef struct {
    void *initial_sp;
    void (*handler[15])(void);
} hdc_m4_vector_table;

__attribute__((section(".vectors"), used))
const hdc_m4_vector_table hdc_m4_vectors = {
    &__stack,
    {
        hdc_m4_reset_handler, /* Reset */
        hdc_m4_fault_handler, /* NMI */
        hdc_m4_fault_handler, /* HardFault */
        hdc_m4_fault_handler, /* MemManage */
        hdc_m4_fault_handler, /* BusFault */
        hdc_m4_fault_handler, /* UsageFault */
        0, 0, 0, 0,           /* reserved */
        hdc_m4_fault_handler, /* SVCall */
        hdc_m4_fault_handler, /* DebugMon */
        0,                    /* reserved */
        hdc_m4_fault_handler, /* PendSV */
        hdc_m4_fault_handler  /* SysTick: never enabled as an interrupt here */
    }
};
