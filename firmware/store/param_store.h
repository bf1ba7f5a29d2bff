/* The parameter store: a payload (the drive's serialised parameter set) kept in two copies on
 * a flash medium, so that a power cut at any moment of a save leaves either the old set or the
 * new one, never a mix.
 *
 * The medium's pages are split into two slots (A: first half, B: second half). Each copy is a
 * header {magic, sequence, length, CRC-32 of header and payload} and the payload. A save
 * writes the slot that does not hold the newest valid copy: erase, program the payload, then
 * program the header last, so a copy only becomes valid once all of it is in flash. A load
 * takes the valid copy with the higher sequence (wrap-safe). */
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

/* Newest valid copy into payload (capacity bytes); its length and sequence out. */
hdc_store_status hdc_store_load(const hdc_flash *flash, uint8_t *payload, uint32_t capacity,
                                uint32_t *length, uint32_t *sequence);

/* Write payload as the new newest copy (sequence = newest + 1, or 1 on an empty medium). */
hdc_store_status hdc_store_save(const hdc_flash *flash, const uint8_t *payload, uint32_t length);

/* Erase both slots (factory reset of the medium). */
hdc_store_status hdc_store_erase(const hdc_flash *flash);

#endif
