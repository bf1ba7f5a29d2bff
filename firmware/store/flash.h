/* A flash-like medium for the parameter store: the one boundary between the portable store
 * and where its bytes live (a file on Linux, RAM in tests and the in-process bench, the last
 * pages of the STM32G474's flash on the drive). Modelled on real NOR flash: erase sets a page
 * to 0xFF, program writes only erased bytes, in aligned units (8 bytes, the STM32G4 double
 * word, RM0440 3.3.7), and a page must be erased again before it is reprogrammed.
 *
 * Ops (all mandatory) return HDC_FLASH_OK or a negative HDC_FLASH_E_*; nothing is retried. */
#ifndef HDC_FLASH_H
#define HDC_FLASH_H

#include <stdint.h>

typedef enum {
    HDC_FLASH_OK = 0,
    HDC_FLASH_E_RANGE = -1,      /* offset/length outside the medium, or page >= page_count */
    HDC_FLASH_E_ALIGN = -2,      /* program offset or length not a multiple of write_unit */
    HDC_FLASH_E_NOT_ERASED = -3, /* program over bytes that are not 0xFF */
    HDC_FLASH_E_IO = -4,         /* the medium failed (file error, flash controller error) */
    HDC_FLASH_E_ECC = -5         /* read of a unit whose data and ECC disagree (an ECC double
                                  * error, left by a cut during its program or erase) */
} hdc_flash_result;

typedef struct {
    int (*read)(void *ctx, uint32_t offset, uint8_t *dst, uint32_t len);
    int (*erase_page)(void *ctx, uint32_t page);
    int (*program)(void *ctx, uint32_t offset, const uint8_t *src, uint32_t len);
} hdc_flash_ops;

typedef struct {
    const hdc_flash_ops *ops;
    void *ctx;             /* the port's medium state, passed to every op */
    uint32_t page_size;    /* bytes per erase page */
    uint32_t page_count;   /* pages reserved for the store; even, >= 2 (two copies) */
    uint32_t write_unit;   /* program granularity, bytes (8 on the STM32G4) */
} hdc_flash;

#endif
