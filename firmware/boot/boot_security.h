/* Security access level 01 of the bootloader (design section 5): the seed and the verify of
 * the key. The key is an Ed25519 signature, by the service key, of
 *     "HDC-UDS-UNLOCK-1" (16 ASCII bytes) || level (1 byte) || seed (32 bytes)
 * and the seed is 16 random bytes (the port's RNG) || the 12-byte device UID || the hardware
 * id, big-endian (as DID F191). A recorded key is worthless for any later seed. The attempt
 * counter, the delays (0x36, 0x37) and the seed's lifetime are the UDS server's (boot_uds). */
#ifndef HDC_BOOT_SECURITY_H
#define HDC_BOOT_SECURITY_H

#include <stdbool.h>
#include <stdint.h>

#include "boot_crypto.h"

enum {
    HDC_BOOT_SEED_RANDOM_BYTES = 16,
    HDC_BOOT_UID_BYTES = 12,
    HDC_BOOT_SEED_BYTES = 32,
    HDC_BOOT_UNLOCK_KEY_BYTES = 64,
    HDC_BOOT_UNLOCK_LEVEL = 1,
    HDC_BOOT_UNLOCK_PREFIX_BYTES = 16
};

/* seed = random || uid || hardware id (big-endian). */
void hdc_boot_security_seed(const uint8_t random[HDC_BOOT_SEED_RANDOM_BYTES],
                            const uint8_t uid[HDC_BOOT_UID_BYTES], uint32_t hardware_id,
                            uint8_t seed[HDC_BOOT_SEED_BYTES]);

/* True only for a key of exactly 64 bytes that is the service key's signature of the
 * message above for this level and seed. */
bool hdc_boot_security_key_valid(const uint8_t service_key[HDC_BOOT_ED25519_KEY_BYTES],
                                 uint8_t level, const uint8_t seed[HDC_BOOT_SEED_BYTES],
                                 const uint8_t *key, uint32_t key_len);

#endif
