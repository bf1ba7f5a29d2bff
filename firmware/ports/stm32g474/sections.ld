/* The output sections every STM32G474 image of this port has (INCLUDE'd by boot.ld,
 * slot_a.ld and slot_b.ld after their MEMORY): the vector table first at ORIGIN(FLASH), code
 * and constants, the .data image, .bss in SRAM, the whole CCM SRAM as the main stack, and the
 * parameter store's pages named but not loaded. Each image's script defines FLASH (where it
 * executes), STORE, RAM and CCMRAM; what differs between the images is only where FLASH is.
 *
 * RAM belongs to whichever image runs: the bootloader's RAM contents are gone once it has
 * reset into an application (the mailbox that carries "boot slot X" across that reset is a
 * TAMP backup register, g4_mailbox.h, not RAM). */
SECTIONS
{
    .vectors :
    {
        __hdc_vectors_start = .;  /* what the reset handlers write to VTOR */
        KEEP(*(.vectors))       /* the core (bootloader) or VTOR (application) reads it here */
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
        . = ALIGN(8);           /* the image ends on a double word: no partial flash unit */
        __hdc_data_end = .;
    } > RAM AT > FLASH
    __hdc_data_load = LOADADDR(.data);
    __hdc_image_end = LOADADDR(.data) + SIZEOF(.data);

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

ASSERT(ADDR(.vectors) == ORIGIN(FLASH), "the vector table must be first in the image")
ASSERT(__hdc_image_end <= ORIGIN(FLASH) + LENGTH(FLASH), "the image does not fit its flash region")
/* board.h's HDC_G4_STORE_OFFSET/SIZE and boot_map.h must name the same pages */
ASSERT(__hdc_param_store_start == 0x0807E000, "parameter store must start at 0x0807E000")
ASSERT(__hdc_param_store_end == 0x08080000, "parameter store must end at the end of flash")
ASSERT(__hdc_stack_top == 0x10008000, "stack top must be the end of CCM SRAM")
