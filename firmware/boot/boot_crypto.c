/* The bootloader's cryptography over the vendored libsodium (see boot_crypto.h). The opaque
 * SHA-256 state is copied in and out of libsodium's own type rather than cast, so no pointer
 * conversion between unrelated types is needed; the copies are small next to a hash block. */
#include "boot_crypto.h"

#include <stddef.h>
#include <string.h>

#include "crypto_hash_sha256.h"
#include "crypto_hash_sha512.h"
#include "crypto_sign_ed25519.h"
#include "utils.h"

/* Compile-time check: libsodium's SHA-256 state fits the opaque buffer. */
typedef char hdc_boot_sha256_state_fits[(sizeof(crypto_hash_sha256_state)
                                         <= sizeof(((hdc_boot_sha256_ctx *)NULL)->opaque)) ? 1 : -1];

void hdc_boot_sha256_init(hdc_boot_sha256_ctx *h)
{
    crypto_hash_sha256_state st;
    if (h != NULL) {
        (void)crypto_hash_sha256_init(&st);
        (void)memset(h->opaque, 0, sizeof(h->opaque));
        (void)memcpy(h->opaque, &st, sizeof(st));
    }
}

void hdc_boot_sha256_update(hdc_boot_sha256_ctx *h, const uint8_t *data, uint32_t len)
{
    crypto_hash_sha256_state st;
    if ((h != NULL) && ((data != NULL) || (len == 0U))) {
        (void)memcpy(&st, h->opaque, sizeof(st));
        (void)crypto_hash_sha256_update(&st, data, (unsigned long long)len);
        (void)memcpy(h->opaque, &st, sizeof(st));
    }
}

void hdc_boot_sha256_final(hdc_boot_sha256_ctx *h, uint8_t digest[HDC_BOOT_SHA256_BYTES])
{
    crypto_hash_sha256_state st;
    if ((h != NULL) && (digest != NULL)) {
        (void)memcpy(&st, h->opaque, sizeof(st));
        (void)crypto_hash_sha256_final(&st, digest);
        (void)memset(h->opaque, 0, sizeof(h->opaque));
    }
}

void hdc_boot_sha256(const uint8_t *data, uint32_t len, uint8_t digest[HDC_BOOT_SHA256_BYTES])
{
    if ((digest != NULL) && ((data != NULL) || (len == 0U))) {
        (void)crypto_hash_sha256(digest, data, (unsigned long long)len);
    }
}

void hdc_boot_sha512(const uint8_t *data, uint32_t len, uint8_t digest[HDC_BOOT_SHA512_BYTES])
{
    if ((digest != NULL) && ((data != NULL) || (len == 0U))) {
        (void)crypto_hash_sha512(digest, data, (unsigned long long)len);
    }
}

bool hdc_boot_ed25519_verify(const uint8_t sig[HDC_BOOT_ED25519_SIG_BYTES], const uint8_t *msg,
                             uint32_t len, const uint8_t pk[HDC_BOOT_ED25519_KEY_BYTES])
{
    bool ok = false;
    if ((sig != NULL) && (pk != NULL) && ((msg != NULL) || (len == 0U))) {
        ok = crypto_sign_ed25519_verify_detached(sig, msg, (unsigned long long)len, pk) == 0;
    }
    return ok;
}

bool hdc_boot_digest_equal(const uint8_t *a, const uint8_t *b, uint32_t len)
{
    bool same = false;
    if ((a != NULL) && (b != NULL)) {
        same = sodium_memcmp(a, b, (size_t)len) == 0;
    }
    return same;
}
