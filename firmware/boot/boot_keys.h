/* The public keys the bootloader trusts: up to two image keys (so a planned key rotation can
 * overlap, design R6) and one service key (security access, boot_security.h). The built-in set
 * is generated from the .pub files of tools/keys/<set>/ into firmware/boot/generated/boot_keys.c
 * (`python -m host.flash.keys c-source`); tests build their own sets with throwaway keys.
 *
 * An image names its signing key by key id: the first 4 bytes of SHA-256(public key), read
 * little-endian (header field 0x01C). */
#ifndef HDC_BOOT_KEYS_H
#define HDC_BOOT_KEYS_H

#include <stdint.h>

#include "boot_crypto.h"

enum { HDC_BOOT_IMAGE_KEY_SLOTS = 2 };

typedef struct {
    uint8_t image_key[HDC_BOOT_IMAGE_KEY_SLOTS][HDC_BOOT_ED25519_KEY_BYTES];
    uint32_t image_key_count;     /* 1 or 2 used entries of image_key */
    uint8_t service_key[HDC_BOOT_ED25519_KEY_BYTES];
} hdc_boot_keys;

/* The set compiled into this build (generated/boot_keys.c). */
const hdc_boot_keys *hdc_boot_built_in_keys(void);

/* Key id of a public key (see above). */
uint32_t hdc_boot_key_id(const uint8_t key[HDC_BOOT_ED25519_KEY_BYTES]);

/* The image key whose id is key_id, or NULL. */
const uint8_t *hdc_boot_image_key(const hdc_boot_keys *keys, uint32_t key_id);

#endif
