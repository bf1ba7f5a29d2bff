/* STM32G474xE (512 KiB flash, 128 KiB SRAM), RM0440 2.4 / 2.2.2 memory map.
 *
 * FLASH  0x08000000, 504 KiB: vectors, code, read-only data, the .data image.
 * STORE  0x0807E000,   8 KiB: the parameter store (g4_flash.c): the last pages of the array,
 *        never written by the image, so `make flash` keeps the stored parameters (openocd
 *        erases only the sectors it programs). Dual bank (DBANK = 1): bank 2, pages 124..127
 *        of 2 KiB, away from the code in bank 1 (which keeps running while bank 2 erases).
 * RAM    0x20000000,  96 KiB: SRAM1 (80 KiB) + SRAM2 (16 KiB), contiguous: .data, .bss.
 * CCMRAM 0x10000000,  32 KiB: the main stack, the whole of it. The drive's state (about
 *        19 KiB) lives in main's frame there, not in a global. Zero wait states on both the
 *        I- and D-bus; below its base there is nothing mapped, so a stack overflow faults
 *        (BusFault) instead of silently overwriting data.
 * (The CCM SRAM is also aliased at 0x20018000, after SRAM2; this script uses one name only.) */
ENTRY(hdc_g4_reset_handler)

MEMORY
{
    FLASH  (rx)  : ORIGIN = 0x08000000, LENGTH = 504K
    STORE  (r)   : ORIGIN = 0x0807E000, LENGTH = 8K
    RAM    (rwx) : ORIGIN = 0x20000000, LENGTH = 96K
    CCMRAM (rw)  : ORIGIN = 0x10000000, LENGTH = 32K
}

SECTIONS
{
    .vectors :
    {
        KEEP(*(.vectors))       /* at 0x08000000: the core loads SP and PC from here */
    } > FLASH

    .text :
    {
        *(.text .text.*)
        *(.rodata .rodata.*)
        . = ALIGN(4);
    } > FLASH

    .ARM.exidx : { *(.ARM.exidx* .gnu.linkonce.armexidx.*) } > FLASH

    .data :
    {
        . = ALIGN(4);
        __hdc_data_start = .;
        *(.data .data.*)
        . = ALIGN(4);
        __hdc_data_end = .;
    } > RAM AT > FLASH
    __hdc_data_load = LOADADDR(.data);

    .bss (NOLOAD) :
    {
        . = ALIGN(4);
        __hdc_bss_start = .;
        *(.bss .bss.* COMMON)
        . = ALIGN(4);
        __hdc_bss_end = .;
    } > RAM

    .stack (NOLOAD) :
    {
        __hdc_stack_limit = .;
        . = . + LENGTH(CCMRAM);
        __hdc_stack_top = .;
    } > CCMRAM

    .param_store (NOLOAD) :
    {
        __hdc_param_store_start = .;
        . = . + LENGTH(STORE);
        __hdc_param_store_end = .;
    } > STORE

    /DISCARD/ : { *(.init) *(.fini) *(.init_array*) *(.fini_array*) *(.preinit_array*) }
}

/* board.h's HDC_G4_STORE_OFFSET/SIZE must name the same pages */
ASSERT(__hdc_param_store_start == 0x0807E000, "parameter store must start at 0x0807E000")
ASSERT(__hdc_param_store_end == 0x08080000, "parameter store must end at the end of flash")
ASSERT(__hdc_stack_top == 0x10008000, "stack top must be the end of CCM SRAM")
