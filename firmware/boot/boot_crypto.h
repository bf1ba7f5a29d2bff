/* The bootloader's cryptography: the only caller of the vendored libsodium subset
 * (third_party/libsodium, 1.0.20-stable from the PyNaCl 1.6.2 sdist). Ed25519 verification
 * (pure Ed25519, RFC 8032, libsodium's crypto_sign_ed25519_verify_detached) and SHA-256;
 * SHA-512 is exposed for the tests (Ed25519 uses it inside). No hand-written crypto here.
 *
 * This header does not include libsodium's: the SHA-256 state is an opaque, suitably sized
 * and aligned buffer (boot_crypto.c checks the size at compile time), so the ports and the
 * cffi cdef see plain C99 types only. */
#ifndef HDC_BOOT_CRYPTO_H
#define HDC_BOOT_CRYPTO_H

#include <stdbool.h>
#include <stdint.h>

enum {
    HDC_BOOT_SHA256_BYTES = 32,
    HDC_BOOT_SHA512_BYTES = 64,
    HDC_BOOT_ED25519_KEY_BYTES = 32,
    HDC_BOOT_ED25519_SIG_BYTES = 64,
    HDC_BOOT_SHA256_STATE_WORDS = 14    /* >= sizeof(crypto_hash_sha256_state) / 8 (104 B) */
};

/* A streaming SHA-256 (init, update any number of times, final). */
typedef struct {
    uint64_t opaque[HDC_BOOT_SHA256_STATE_WORDS];
} hdc_boot_sha256_ctx;

void hdc_boot_sha256_init(hdc_boot_sha256_ctx *h);
void hdc_boot_sha256_update(hdc_boot_sha256_ctx *h, const uint8_t *data, uint32_t len);
void hdc_boot_sha256_final(hdc_boot_sha256_ctx *h, uint8_t digest[HDC_BOOT_SHA256_BYTES]);

/* One-shot digests. */
void hdc_boot_sha256(const uint8_t *data, uint32_t len, uint8_t digest[HDC_BOOT_SHA256_BYTES]);
void hdc_boot_sha512(const uint8_t *data, uint32_t len, uint8_t digest[HDC_BOOT_SHA512_BYTES]);

/* True only if sig is a valid Ed25519 signature of msg[0..len) by public key pk. libsodium
 * also refuses non-canonical signatures (S >= L), small-order keys and R points. */
bool hdc_boot_ed25519_verify(const uint8_t sig[HDC_BOOT_ED25519_SIG_BYTES], const uint8_t *msg,
                             uint32_t len, const uint8_t pk[HDC_BOOT_ED25519_KEY_BYTES]);

/* Constant-time comparison of two digests (no early exit on the first differing byte). */
bool hdc_boot_digest_equal(const uint8_t *a, const uint8_t *b, uint32_t len);

#endif
