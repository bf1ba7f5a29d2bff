/* The parameter store: a payload (the drive's serialised parameter set) kept in two copies on
 * a flash medium, so that a power cut at any moment of a save leaves either the old set or the
 * new one, never a mix.
 *
 * The medium's pages are split into two slots (A: first half, B: second half). Each copy is a
 * header {magic, sequence, length, CRC-32 of header and payload} and the payload. A save
 * writes the slot that does not hold the newest valid copy: erase, program the payload, then
 * program the header last, so a copy only becomes valid once all of it is in flash. A load
 * takes the valid copy with the higher sequence (wrap-safe).
 *
 * A slot holds no copy (erased, a save cut before its header, or data the store never wrote:
 * no magic), a valid copy, or a damaged one (our magic, give or take a few bits, but not a
 * valid copy: a flipped bit, a torn header, a bad cell). A damaged copy is never taken for
 * no copy: the load says what it found (hdc_store_health), and only a save erases a damaged
 * copy, the save that replaces it (a save goes into a slot without a copy when there is one,
 * else over the damaged copy, never over the only valid one; once the new copy is in, a
 * damaged copy left in the other slot is erased: it is superseded). */
#ifndef HDC_PARAM_STORE_H
#define HDC_PARAM_STORE_H

#include <stdint.h>

#include "flash.h"

enum { HDC_STORE_MAX_PAYLOAD = 1024 };

typedef enum {
    HDC_STORE_OK = 0,
    HDC_STORE_EMPTY = 1,        /* no valid copy (a new or erased medium): use defaults */
    HDC_STORE_E_ARG = 2,        /* NULL pointer, medium geometry unusable, payload too big */
    HDC_STORE_E_IO = 3,         /* the medium failed an operation */
    HDC_STORE_E_VERIFY = 4      /* read-back after a save did not match */
} hdc_store_status;

/* What a load found in the two slots. */
typedef enum {
    HDC_STORE_HEALTH_EMPTY = 0,     /* no copy in either slot: nothing saved (or reset) */
    HDC_STORE_HEALTH_GOOD = 1,      /* the newest valid copy; the other slot valid or no copy */
    HDC_STORE_HEALTH_RECOVERED = 2, /* a valid copy, the other slot damaged: the damaged one
                                     * may have held a newer set (its sequence cannot be
                                     * trusted), so the loaded set may be older than the last
                                     * save */
    HDC_STORE_HEALTH_CORRUPT = 3    /* no valid copy, at least one damaged: the saved set is lost */
} hdc_store_health;

/* Newest valid copy into payload (capacity bytes); its length and sequence out. */
hdc_store_status hdc_store_load(const hdc_flash *flash, uint8_t *payload, uint32_t capacity,
                                uint32_t *length, uint32_t *sequence);

/* The same, and what the slots hold (health may be NULL). The status is hdc_store_load's:
 * OK for RECOVERED, EMPTY for CORRUPT. health is CORRUPT on E_IO and E_ARG (not known). */
hdc_store_status hdc_store_load_checked(const hdc_flash *flash, uint8_t *payload,
                                        uint32_t capacity, uint32_t *length,
                                        uint32_t *sequence, hdc_store_health *health);

/* Write payload as the new newest copy (sequence = newest + 1, or 1 on an empty medium). */
hdc_store_status hdc_store_save(const hdc_flash *flash, const uint8_t *payload, uint32_t length);

/* Erase both slots (factory reset of the medium). */
hdc_store_status hdc_store_erase(const hdc_flash *flash);

#endif
