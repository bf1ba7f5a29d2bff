/* The vector table's type and the entry points the two images' tables name (startup.c for
 * the application, boot_startup.c for the bootloader). */
#ifndef HDC_G4_STARTUP_H
#define HDC_G4_STARTUP_H

#include <stdint.h>

#include "board.h"

typedef void (*hdc_g4_handler)(void);

/* The table as a struct, so that the stack pointer (an object address) and the handlers
 * (function addresses) keep their own types: no pointer casts in ISO C. 16 system entries
 * (the first is the stack), then the 102 interrupts of RM0440 table 97. */
typedef struct {
    uint32_t *initial_sp;
    hdc_g4_handler system[15];
    hdc_g4_handler irq[HDC_G4_IRQ_COUNT];
} hdc_g4_vector_table;

/* sections.ld: the start of this image's .vectors, what each reset handler writes to VTOR
 * (only its address is used), and the .data and .bss bounds. */
extern const uint32_t __hdc_vectors_start;
extern uint32_t __hdc_data_load[];
extern uint32_t __hdc_data_start[];
extern uint32_t __hdc_data_end[];
extern uint32_t __hdc_bss_start[];
extern uint32_t __hdc_bss_end[];
extern uint32_t __hdc_stack_top[];

#define HDC_G4_SCB_VTOR (*(volatile uint32_t *)0xE000ED08UL)
#define HDC_G4_SCB_CPACR (*(volatile uint32_t *)0xE000ED88UL)
#define HDC_G4_CPACR_CP10_CP11 (0xFUL << 20)

/* Grant the FPU (CPACR, ARMv7-M B3.2.20): both images are built with -mfloat-abi=hard and
 * the first VFP instruction faults without it. */
static inline void hdc_g4_grant_fpu(void)
{
    HDC_G4_SCB_CPACR |= HDC_G4_CPACR_CP10_CP11;
    __asm__ volatile("dsb\n\tisb" ::: "memory");
}

/* What a C program needs before main, shared by both reset handlers: .data copied from
 * flash, .bss zeroed, VTOR at this image's own table (wherever it was linked). There is no
 * C library start-up (-nostartfiles): nothing here needs one. */
static inline void hdc_g4_start_c_runtime(void)
{
    uint32_t *src = __hdc_data_load;
    uint32_t *dst = __hdc_data_start;
    while (dst < __hdc_data_end) {
        *dst = *src;
        ++dst;
        ++src;
    }
    dst = __hdc_bss_start;
    while (dst < __hdc_bss_end) {
        *dst = 0U;
        ++dst;
    }
    HDC_G4_SCB_VTOR = (uint32_t)(uintptr_t)&__hdc_vectors_start;
    __asm__ volatile("dsb\n\tisb" ::: "memory");
}

/* The application's (startup.c, main.c). */
void hdc_g4_reset_handler(void);
void hdc_g4_fdcan1_it0_handler(void);
void hdc_g4_tim6_handler(void);
int main(void);

#endif
