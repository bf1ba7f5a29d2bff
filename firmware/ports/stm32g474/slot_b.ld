/* The drive application linked to execute in place from slot B (design section 1): the slot
 * is 208 KiB at 0x08040000 (bank 2 pages 0-103, global 128-231, with DBANK = 1). Its first
 * 512 bytes are the image's header area (header, signature, marks), written by the bootloader, never by the linker; the
 * application's vector table is the payload's first byte at 0x08040200 (VTOR needs the table
 * aligned to 512: 118 entries x 4 B rounded up to a power of two). The same objects are
 * linked once per slot (slot_a.ld, slot_b.ld): the two images differ only in their addresses.
 *
 *   HEADER 0x08040000    512 B  the header area (NOLOAD: not part of the image file)
 *   FLASH  0x08040200  212,480 B  vectors, code, constants, the .data image (the payload)
 *   BOOTINFO 0x0800BF00  256 B  the bootloader's boot info block, read for DID F180
 *   STORE  0x0807E000   8 KiB   the parameter store (g4_flash.c), never loaded
 *   RAM    0x20000000  96 KiB   SRAM1 + SRAM2: .data, .bss
 *   CCMRAM 0x10000000  32 KiB   the main stack; the drive state (~19 KiB) is in main's frame */
ENTRY(hdc_g4_reset_handler)

MEMORY
{
    HEADER   (r)   : ORIGIN = 0x08040000, LENGTH = 0x200
    FLASH    (rx)  : ORIGIN = 0x08040200, LENGTH = 0x33E00
    BOOTINFO (r)   : ORIGIN = 0x0800BF00, LENGTH = 0x100
    STORE    (r)   : ORIGIN = 0x0807E000, LENGTH = 8K
    RAM      (rwx) : ORIGIN = 0x20000000, LENGTH = 96K
    CCMRAM   (rw)  : ORIGIN = 0x10000000, LENGTH = 32K
}

SECTIONS
{
    .slot_header (NOLOAD) :
    {
        __hdc_slot_start = .;
        . = . + LENGTH(HEADER);
    } > HEADER

    .boot_info_ref (NOLOAD) :
    {
        __hdc_boot_info_start = .;
        . = . + LENGTH(BOOTINFO);
    } > BOOTINFO
}

INCLUDE sections.ld

ASSERT(__hdc_slot_start == 0x08040000, "slot B starts at 0x08040000")
ASSERT(ADDR(.vectors) == 0x08040200, "the application's vector table must be at slot B + 0x200")
