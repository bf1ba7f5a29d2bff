/* The STM32G474 bootloader (design section 1): the first 48 KiB of flash, bank 1 pages 0-23
 * with DBANK = 1 (write-protected at the factory, WRP), where the core starts after every
 * reset. Its last 256 bytes are the boot info block (g4_boot_info.h: magic, layout version,
 * hardware id, version string) that the application reads for DID F180; the rest is vectors
 * and code. (The key fingerprints of DID FD01 reach the application in the backup-register
 * hand-off instead, g4_mailbox.h: they are computed from the keys at run time.)
 *
 *   FLASH    0x08000000 32,512 B  vectors, code, constants, the .data image
 *   BOOTINFO 0x0800BF00    256 B  .boot_info (boot_port.c), fixed address
 *   STORE  0x0807E000   8 KiB   the parameter store: named, never loaded or written here
 *   RAM, CCMRAM as the application's (sections.ld) */
ENTRY(hdc_g4_boot_reset_handler)

MEMORY
{
    FLASH  (rx)  : ORIGIN = 0x08000000, LENGTH = 0xBF00
    BOOTINFO (r) : ORIGIN = 0x0800BF00, LENGTH = 0x100
    STORE  (r)   : ORIGIN = 0x0807E000, LENGTH = 8K
    RAM    (rwx) : ORIGIN = 0x20000000, LENGTH = 96K
    CCMRAM (rw)  : ORIGIN = 0x10000000, LENGTH = 32K
}

INCLUDE sections.ld

SECTIONS
{
    .boot_info :
    {
        __hdc_boot_info_start = .;
        KEEP(*(.boot_info))
        . = ORIGIN(BOOTINFO) + LENGTH(BOOTINFO);
    } > BOOTINFO =0xFF
}

ASSERT(ADDR(.vectors) == 0x08000000, "the bootloader's vector table must be at 0x08000000")
ASSERT(__hdc_boot_info_start == 0x0800BF00, "the boot info block must be at 0x0800BF00")
