/* What the mps2-an386 test image needs from the machine: SysTick as an instruction counter
 * (under QEMU -icount shift=0) and semihosting calls that do not go through newlib. */
#ifndef HDC_M4_PORT_H
#define HDC_M4_PORT_H

#include <stdint.h>

/* Executed instructions per SysTick count under `-icount shift=0` on mps2-an386: one
 * instruction per ns of virtual time, SysTick on the 25 MHz processor clock. The bench checks
 * it against a known loop before it trusts any count (hdc_m4_known_loop). */
#define HDC_M4_INSTRUCTIONS_PER_TICK 40

/* Instructions per iteration of the closing poll loop of hdc_m4_count: the resolution. */
#define HDC_M4_POLL_INSTRUCTIONS 4

/* SysTick running from the processor clock, free-running over its 24 bits, no interrupt. */
void hdc_m4_systick_start(void);

/* The current SysTick value (counts down). */
uint32_t hdc_m4_systick_now(void);

/* SysTick counts from 'earlier' to 'later' (two values of hdc_m4_systick_now()), mod 2^24. */
uint32_t hdc_m4_systick_elapsed(uint32_t earlier, uint32_t later);

/* Prints a message through semihosting SYS_WRITE0 and stops QEMU with a failure status
 * (SYS_EXIT, reason "run-time error"): usable from a fault handler, where newlib is not. */
void hdc_m4_semihost_fault_exit(void);

/* Executes exactly 2 * iterations instructions in a subs/bne loop, plus the call: the known
 * workload that calibrates SysTick against executed instructions. iterations >= 1. */
void hdc_m4_known_loop(uint32_t iterations);

typedef void (*hdc_m4_work)(void *ctx);

/* Instructions spent in work(ctx), plus a constant harness overhead, to within
 * HDC_M4_POLL_INSTRUCTIONS: waits for a SysTick edge, runs work, then counts poll-loop
 * iterations up to the next edge (a vernier on the 40-instruction SysTick grain). Only
 * meaningful under -icount shift=0; subtract the count of a dummy work of the same shape. */
int32_t hdc_m4_count(hdc_m4_work work, void *ctx);

/* Stack high-water mark: paint_stack fills 'bytes' below the caller's stack pointer with a
 * pattern; stack_peak later finds how deep anything has written since. The caller owns the
 * probe (no hidden state). */
typedef struct {
    uintptr_t top;  /* first address above the painted area */
    uint32_t words; /* painted words below top */
} hdc_m4_stack_probe;

void hdc_m4_stack_paint(hdc_m4_stack_probe *probe, uint32_t bytes);

/* Bytes of the painted area that were written since hdc_m4_stack_paint. */
uint32_t hdc_m4_stack_peak(const hdc_m4_stack_probe *probe);

#endif
