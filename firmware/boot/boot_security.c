/* Security access level 01: seed and key verify (see boot_security.h). */
#include "boot_security.h"

#include <stddef.h>
#include <string.h>

enum { MESSAGE_BYTES = HDC_BOOT_UNLOCK_PREFIX_BYTES + 1 + HDC_BOOT_SEED_BYTES };

void hdc_boot_security_seed(const uint8_t random[HDC_BOOT_SEED_RANDOM_BYTES],
                            const uint8_t uid[HDC_BOOT_UID_BYTES], uint32_t hardware_id,
                            uint8_t seed[HDC_BOOT_SEED_BYTES])
{
    if ((random == NULL) || (uid == NULL) || (seed == NULL)) {
        return;
    }
    (void)memcpy(seed, random, (size_t)HDC_BOOT_SEED_RANDOM_BYTES);
    (void)memcpy(&seed[HDC_BOOT_SEED_RANDOM_BYTES], uid, (size_t)HDC_BOOT_UID_BYTES);
    seed[28] = (uint8_t)(hardware_id >> 24);
    seed[29] = (uint8_t)((hardware_id >> 16) & 0xFFU);
    seed[30] = (uint8_t)((hardware_id >> 8) & 0xFFU);
    seed[31] = (uint8_t)(hardware_id & 0xFFU);
}

bool hdc_boot_security_key_valid(const uint8_t service_key[HDC_BOOT_ED25519_KEY_BYTES],
                                 uint8_t level, const uint8_t seed[HDC_BOOT_SEED_BYTES],
                                 const uint8_t *key, uint32_t key_len)
{
    static const uint8_t PREFIX[HDC_BOOT_UNLOCK_PREFIX_BYTES] = {
        'H', 'D', 'C', '-', 'U', 'D', 'S', '-', 'U', 'N', 'L', 'O', 'C', 'K', '-', '1'
    };
    uint8_t msg[MESSAGE_BYTES];
    if ((service_key == NULL) || (seed == NULL) || (key == NULL)
        || (key_len != (uint32_t)HDC_BOOT_UNLOCK_KEY_BYTES)) {
        return false;
    }
    (void)memcpy(msg, PREFIX, sizeof(PREFIX));
    msg[HDC_BOOT_UNLOCK_PREFIX_BYTES] = level;
    (void)memcpy(&msg[HDC_BOOT_UNLOCK_PREFIX_BYTES + 1], seed, (size_t)HDC_BOOT_SEED_BYTES);
    return hdc_boot_ed25519_verify(key, msg, (uint32_t)MESSAGE_BYTES, service_key);
}
