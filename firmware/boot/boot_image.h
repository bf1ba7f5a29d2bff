/* The image header and a slot's classification (design sections 2 and 3.1).
 *
 * Header area (512 B at the slot base), all integers little-endian:
 *   0x000 magic "HDCI"   0x004 format (1)   0x006 area size (512)   0x008 hardware id
 *   0x00C flags          0x010 load address 0x014 payload length    0x018 version code
 *   0x01C key id         0x020 SHA-256 of the payload (32)          0x040 version string (32)
 *   0x060 reserved, zero (32)               0x080 Ed25519 signature of bytes 0x000-0x07F (64)
 *   0x0C0-0x1BF 0xFF, never programmed
 *   0x1C0 mark installed: 'I','N', install sequence (u32), CRC-16/CCITT-FALSE of those 6 bytes
 *   0x1C8 mark tried:     any non-erased value (a torn one too) means tried
 *   0x1D0 mark confirmed: only the exact 8 bytes "CONFIRMD" count
 *   0x1D8-0x1FF 0xFF, reserved marks
 * The payload (payload_length bytes) starts at the load address = slot base + 0x200.
 *
 * Verification order (cheap and early first), everywhere: magic/format -> hardware id ->
 * load address == slot base + 0x200 -> length bound -> key id known -> Ed25519 over the
 * 128 signed bytes -> SHA-256 of the payload read back from flash. */
#ifndef HDC_BOOT_IMAGE_H
#define HDC_BOOT_IMAGE_H

#include <stdbool.h>
#include <stdint.h>

#include "boot_crypto.h"
#include "boot_keys.h"
#include "boot_map.h"
#include "flash.h"

enum {
    HDC_BOOT_MAGIC = 0x49434448,           /* "HDCI" little-endian */
    HDC_BOOT_HEADER_FORMAT = 1,
    HDC_BOOT_SIGNED_BYTES = 0x80,          /* what the signature covers */
    HDC_BOOT_HEADER_BYTES = 0xC0,          /* signed bytes + signature: all the bootloader programs */
    HDC_BOOT_SIGNATURE_OFFSET = 0x80,
    HDC_BOOT_VERSION_BYTES = 32,
    HDC_BOOT_HEADER_RESERVED_BYTES = 32,
    HDC_BOOT_FLAG_SLOT_LINKED = 1,         /* flags bit 0: linked to execute in place */
    HDC_BOOT_MARK_BYTES = 8,
    HDC_BOOT_MARK_INSTALLED = 0x1C0,       /* offsets in the header area */
    HDC_BOOT_MARK_TRIED = 0x1C8,
    HDC_BOOT_MARK_CONFIRMED = 0x1D0,
    HDC_BOOT_MAGIC_TOLERANCE_BITS = 4,     /* magic within 4 bits: damaged, not empty (as the store) */
    HDC_BOOT_CONFIRM_CYCLES = 1000         /* taken SYNCs before an image confirms itself (Q5) */
};

/* The header's fields, parsed. */
typedef struct {
    uint32_t magic;
    uint16_t format;
    uint16_t area_size;
    uint32_t hardware_id;
    uint32_t flags;
    uint32_t load_address;
    uint32_t payload_length;
    uint32_t version_code;                 /* major<<24 | minor<<16 | patch<<8 | build */
    uint32_t key_id;
    uint8_t payload_sha256[HDC_BOOT_SHA256_BYTES];
    uint8_t version[HDC_BOOT_VERSION_BYTES];   /* ASCII, NUL-padded (not NUL-terminated if full) */
    uint8_t reserved[HDC_BOOT_HEADER_RESERVED_BYTES];
    uint8_t signature[HDC_BOOT_ED25519_SIG_BYTES];
} hdc_boot_header;

/* Why a slot or a header is not (yet) acceptable. The values are stable: they are the status
 * byte of RoutineControl FF01 (0 = installed candidate) and the refusal reason in DID FD00. */
typedef enum {
    HDC_BOOT_OK = 0,
    HDC_BOOT_R_EMPTY = 1,          /* no magic (erased, or more than 4 bits off) */
    HDC_BOOT_R_MAGIC = 2,          /* magic a few bits off: a damaged header */
    HDC_BOOT_R_FORMAT = 3,         /* header format or area size not ours */
    HDC_BOOT_R_HARDWARE = 4,       /* for another board */
    HDC_BOOT_R_LOAD_ADDRESS = 5,   /* linked for the other slot (or anywhere else) */
    HDC_BOOT_R_LENGTH = 6,         /* payload length 0, above the slot, or != the download size */
    HDC_BOOT_R_KEY = 7,            /* key id names no trusted image key */
    HDC_BOOT_R_SIGNATURE = 8,      /* Ed25519 over the signed bytes fails */
    HDC_BOOT_R_HASH = 9,           /* payload SHA-256 read back from flash differs */
    HDC_BOOT_R_ECC = 10,           /* an ECC double error in the header or payload */
    HDC_BOOT_R_IO = 11,            /* the medium failed otherwise */
    HDC_BOOT_R_NOT_INSTALLED = 12  /* a valid image without a valid installed mark */
} hdc_boot_reason;

typedef enum {
    HDC_BOOT_EMPTY = 0,
    HDC_BOOT_DAMAGED = 1,
    HDC_BOOT_FOREIGN = 2,          /* signature valid, but another hardware id or load address */
    HDC_BOOT_VALID = 3
} hdc_boot_class;

typedef enum {
    HDC_BOOT_MARK_ERASED = 0,      /* all 0xFF */
    HDC_BOOT_MARK_SET = 1,         /* the exact value the writer programs */
    HDC_BOOT_MARK_BAD = 2,         /* programmed, but not that value (a torn program) */
    HDC_BOOT_MARK_UNREADABLE = 3   /* read failed: ECC double error or I/O */
} hdc_boot_mark_state;

/* What a slot holds, read from flash only. */
typedef struct {
    hdc_boot_class cls;
    hdc_boot_reason reason;        /* OK for a candidate, else why not */
    bool header_parsed;            /* header holds the parsed fields (magic and format were ours) */
    hdc_boot_header header;
    hdc_boot_mark_state installed_mark;
    hdc_boot_mark_state tried_mark;
    hdc_boot_mark_state confirmed_mark;
    uint32_t sequence;             /* install sequence, if installed */
    bool candidate;                /* VALID and a valid installed mark */
    bool tried;                    /* tried mark not erased (torn and unreadable count as tried) */
    bool confirmed;                /* confirmed mark exactly "CONFIRMD" */
} hdc_boot_slot_info;

/* What the bootloader checks images against. kick (optional, may be NULL) is called between
 * long flash steps (each page erased, every few KiB hashed): the STM32 port feeds its IWDG. */
typedef struct {
    uint32_t hardware_id;          /* this board's (boot_ids.h) */
    const hdc_boot_keys *keys;
    void (*kick)(void *ctx);
    void *kick_ctx;
} hdc_boot_config;

/* Parse the fields of a header from its first HDC_BOOT_HEADER_BYTES bytes (len >= that, else
 * R_LENGTH). Returns OK, R_EMPTY, R_MAGIC or R_FORMAT; *out is filled in every case. */
hdc_boot_reason hdc_boot_header_parse(const uint8_t *bytes, uint32_t len, hdc_boot_header *out);

/* Everything about a header except the payload hash, in the order above, for an image that
 * is to live in `slot`. bytes: the first HDC_BOOT_HEADER_BYTES bytes of the header area. */
hdc_boot_reason hdc_boot_header_check(const uint8_t *bytes, uint32_t len, hdc_boot_slot slot,
                                      const hdc_boot_config *cfg, hdc_boot_header *out);

/* Classify a slot: header, signature, payload hash from flash, marks. */
void hdc_boot_classify(const hdc_flash *flash, const hdc_boot_config *cfg, hdc_boot_slot slot,
                       hdc_boot_slot_info *out);

/* The 8 bytes of the installed mark for an install sequence. */
void hdc_boot_mark_installed_bytes(uint32_t sequence, uint8_t out[HDC_BOOT_MARK_BYTES]);

typedef enum {
    HDC_BOOT_MARK_KIND_TRIED = 0,      /* "TRIEDIMG" (any non-erased value reads as tried) */
    HDC_BOOT_MARK_KIND_CONFIRMED = 1   /* "CONFIRMD" (only this exact value confirms) */
} hdc_boot_mark_kind;

/* The 8 bytes the writer programs for a tried or confirmed mark. */
void hdc_boot_mark_value(hdc_boot_mark_kind kind, uint8_t out[HDC_BOOT_MARK_BYTES]);

/* CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF, no reflection, no final xor). */
uint16_t hdc_boot_crc16(const uint8_t *data, uint32_t len);

/* True if a is a newer install sequence than b (wrap-safe, like the store's). */
bool hdc_boot_seq_newer(uint32_t a, uint32_t b);

#endif
