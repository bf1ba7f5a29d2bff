/* Memory map of QEMU's mps2-an386 (Cortex-M4F): ZBT SSRAM1 at 0x00000000 holds the code and
 * the vector table (read-only data too, as on a flash MCU), ZBT SSRAM2/3 at 0x20000000 the
 * data. Sizes are what QEMU models; the real board's part will be smaller and its own
 * script will say so. */
ENTRY(hdc_m4_reset_handler)

MEMORY
{
    FLASH (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
    RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}

/* The main stack, 16 kB (the image peaks at about 5 kB below main: the M line of the
 * equivalence run, the last BENCH line). The reset handler runs on it; newlib's rdimon crt0
 * then moves SP to the stack base that semihosting SYS_HEAPINFO reports, which under QEMU is
 * the top of the 16 MB PSRAM (0x22000000), and falls back to __stack only when that is 0. */
STACK_SIZE = 0x4000;

SECTIONS
{
    .text :
    {
        KEEP(*(.vectors))      /* must be at 0: the core loads SP and PC from here */
        *(.text .text.*)
        KEEP(*(.init))
        KEEP(*(.fini))
        *(.rodata .rodata.*)
        . = ALIGN(4);
    } > FLASH

    /* C++/newlib init and fini arrays (newlib's __libc_init_array walks them) */
    .preinit_array : { PROVIDE_HIDDEN(__preinit_array_start = .); KEEP(*(.preinit_array)) PROVIDE_HIDDEN(__preinit_array_end = .); } > FLASH
    .init_array    : { PROVIDE_HIDDEN(__init_array_start = .); KEEP(*(SORT(.init_array.*))) KEEP(*(.init_array)) PROVIDE_HIDDEN(__init_array_end = .); } > FLASH
    .fini_array    : { PROVIDE_HIDDEN(__fini_array_start = .); KEEP(*(SORT(.fini_array.*))) KEEP(*(.fini_array)) PROVIDE_HIDDEN(__fini_array_end = .); } > FLASH
    .ARM.exidx     : { *(.ARM.exidx* .gnu.linkonce.armexidx.*) } > FLASH

    /* Initialised data: QEMU's -kernel loads it straight at its RAM address (no copy loop
     * is needed under QEMU; a flash part would copy it from its load address). */
    .data :
    {
        *(.data .data.*)
        . = ALIGN(4);
    } > RAM

    .bss (NOLOAD) :
    {
        __bss_start__ = .;     /* newlib's crt0 zeroes __bss_start__ .. __bss_end__ */
        *(.bss .bss.* COMMON)
        . = ALIGN(8);
        __bss_end__ = .;
    } > RAM

    __end__ = .;               /* newlib's sbrk starts its heap here (our code uses none) */
    end = __end__;

    .stack (NOLOAD) :
    {
        . = ALIGN(8);
        __stack_limit = .;
        . = . + STACK_SIZE;
        . = ALIGN(8);
        __stack = .;           /* initial SP (vector table) and crt0's fallback */
    } > RAM
}
