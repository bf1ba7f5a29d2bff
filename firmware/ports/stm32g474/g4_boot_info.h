/* The bootloader's boot info block: the last 256 bytes of its 48 KiB (0x0800BF00, boot.ld),
 * a constant of the bootloader image that the application reads for DID F180. Written at
 * the factory with the bootloader and never again (the bootloader is not updatable over CAN,
 * design R6), so its reads are plain: no cut can have torn it. All integers little-endian.
 *
 *   0x00  magic "HDBI" (0x49424448)
 *   0x04  layout: 1 = this block and the flash map of boot_map.h
 *   0x08  hardware id (boot_ids.h) the bootloader was built for
 *   0x0C  0
 *   0x10  version string, 32 bytes ASCII NUL-padded (DID F180)
 *   0x30  0xFF up to 0x100 */
#ifndef HDC_G4_BOOT_INFO_H
#define HDC_G4_BOOT_INFO_H

#include <stdint.h>

enum {
    HDC_G4_BOOT_INFO_MAGIC = 0x49424448,
    HDC_G4_BOOT_INFO_LAYOUT = 1,
    HDC_G4_BOOT_INFO_VERSION_OFFSET = 0x10,
    HDC_G4_BOOT_INFO_VERSION_BYTES = 32,
    HDC_G4_BOOT_INFO_USED_BYTES = 0x30
};

typedef struct {
    uint32_t magic;
    uint32_t layout;
    uint32_t hardware_id;
    uint32_t reserved;
    char version[HDC_G4_BOOT_INFO_VERSION_BYTES];
} hdc_g4_boot_info;

#endif
