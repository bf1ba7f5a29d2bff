/* mps2-an386 machine access: SysTick, semihosting exit, the instruction-count harness. */
#include "m4_port.h"

#define SYST_CSR (*(volatile uint32_t *)0xE000E010UL)
#define SYST_RVR (*(volatile uint32_t *)0xE000E014UL)
#define SYST_CVR_ADDR 0xE000E018UL
#define SYST_CVR (*(volatile uint32_t *)SYST_CVR_ADDR)

#define SYST_CSR_ENABLE 0x1UL
#define SYST_CSR_CLKSOURCE_CPU 0x4UL
#define SYST_MASK 0x00FFFFFFUL

void hdc_m4_systick_start(void)
{
    SYST_CSR = 0UL;
    SYST_RVR = SYST_MASK; /* the longest period: differences stay valid over 2^24 counts */
    SYST_CVR = 0UL;       /* any write clears the counter; it reloads on the next count */
    SYST_CSR = SYST_CSR_ENABLE | SYST_CSR_CLKSOURCE_CPU;
}

uint32_t hdc_m4_systick_now(void)
{
    return SYST_CVR;
}

uint32_t hdc_m4_systick_elapsed(uint32_t earlier, uint32_t later)
{
    return (earlier - later) & SYST_MASK; /* a down counter */
}

void hdc_m4_semihost_fault_exit(void)
{
    static const char message[] = "\nFAULT: the image took an exception\n";
    register uint32_t r0 __asm__("r0") = 0x04UL; /* SYS_WRITE0 */
    register const char *r1 __asm__("r1") = message;
    __asm__ volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
    {
        register uint32_t e0 __asm__("r0") = 0x18UL;    /* SYS_EXIT */
        register uint32_t e1 __asm__("r1") = 0x20023UL; /* ADP_Stopped_RunTimeErrorUnknown */
        __asm__ volatile("bkpt 0xab" : "+r"(e0) : "r"(e1) : "memory");
    }
    for (;;) {
    }
}

void hdc_m4_known_loop(uint32_t iterations)
{
    /* two instructions per iteration, nothing the compiler can reorder or remove */
    __asm__ volatile("1:\n\t"
                     "subs %0, %0, #1\n\t"
                     "bne 1b"
                     : "+r"(iterations)
                     :
                     : "cc");
}

/* noinline/noclone: the harness around work() must be the same code for every work, so that
 * the dummy's count is the overhead of all of them. */
__attribute__((noinline, noclone)) int32_t hdc_m4_count(hdc_m4_work work, void *ctx)
{
    const volatile uint32_t *cvr = (const volatile uint32_t *)SYST_CVR_ADDR;
    uint32_t first, last, seen, spins = 0U;
    /* start just after a SysTick edge (within the 3-instruction poll) */
    __asm__ volatile("ldr %[seen], [%[cvr]]\n\t"
                     "1:\n\t"
                     "ldr %[first], [%[cvr]]\n\t"
                     "cmp %[first], %[seen]\n\t"
                     "beq 1b"
                     : [first] "=&r"(first), [seen] "=&r"(seen)
                     : [cvr] "r"(cvr)
                     : "cc", "memory");
    work(ctx);
    /* then count 4-instruction polls until the next edge: the part of the last count the
     * work did not use */
    __asm__ volatile("ldr %[last], [%[cvr]]\n\t"
                     "2:\n\t"
                     "adds %[spins], %[spins], #1\n\t"
                     "ldr %[seen], [%[cvr]]\n\t"
                     "cmp %[seen], %[last]\n\t"
                     "beq 2b"
                     : [last] "=&r"(last), [seen] "=&r"(seen), [spins] "+r"(spins)
                     : [cvr] "r"(cvr)
                     : "cc", "memory");
    return (int32_t)(hdc_m4_systick_elapsed(first, last) * (uint32_t)HDC_M4_INSTRUCTIONS_PER_TICK)
           - (int32_t)(spins * (uint32_t)HDC_M4_POLL_INSTRUCTIONS);
}

#define STACK_PATTERN 0x5AC3A55CUL

void hdc_m4_stack_paint(hdc_m4_stack_probe *probe, uint32_t bytes)
{
    uintptr_t sp;
    volatile uint32_t *p;
    uint32_t i;
    __asm__ volatile("mov %0, sp" : "=r"(sp));
    /* 64 bytes of margin: this function's own frame lies just below sp and is in use */
    probe->top = (sp - 64U) & ~(uintptr_t)7U;
    probe->words = bytes / 4U;
    p = (volatile uint32_t *)(probe->top - 4U * probe->words);
    for (i = 0U; i < probe->words; ++i) {
        p[i] = STACK_PATTERN;
    }
}

uint32_t hdc_m4_stack_peak(const hdc_m4_stack_probe *probe)
{
    const volatile uint32_t *p = (const volatile uint32_t *)(probe->top - 4U * probe->words);
    uint32_t i = 0U;
    while (i < probe->words && p[i] == STACK_PATTERN) {
        ++i;
    }
    return 4U * (probe->words - i);
}
