/* Hardware ids of the images this project builds (image header field 0x008). The bootloader
 * boots only an image whose id equals its own board's: an STM32 image in the native drive's
 * flash file (or the reverse) is FOREIGN, refused at the first TransferData with NRC 0x31.
 * Layout: two ASCII-ish bytes naming the platform, then a 16-bit board revision. */
#ifndef HDC_BOOT_IDS_H
#define HDC_BOOT_IDS_H

enum {
    HDC_BOOT_HW_STM32G474_REV1 = 0x47340001, /* "G4" + rev 1: the STM32G474 drive board */
    HDC_BOOT_HW_LINUX_X86_64 = 0x4C780001    /* "Lx" + 1: the native drive (hdc-drive, x86-64) */
};

#endif
