/* The Linux port's flash medium: the parameter store's pages in a file, with the semantics of
 * the target's NOR flash (erase to 0xFF, program only erased bytes in 8-byte units), so the
 * store code runs unchanged and a store image means the same on the bench and the drive.
 * Every erase and program is followed by fsync: a killed process or a host crash leaves the
 * file as a real power cut leaves flash (at most the op in flight is incomplete), which is
 * exactly what the two-copy store is built to survive. */
#ifndef HDC_FLASH_FILE_H
#define HDC_FLASH_FILE_H

#include <stdint.h>

#include "flash.h"

enum { HDC_FLASH_FILE_WRITE_UNIT = 8 }; /* the STM32G4 double word */

typedef struct {
    int fd;              /* -1 when closed */
    uint32_t size;       /* page_size * page_count: the file's exact length */
    uint32_t page_size;
    uint32_t page_count;
} hdc_flash_file;

/* Opens the medium in path, creating it erased (all 0xFF) if it does not exist; fills *flash
 * to use it. HDC_FLASH_OK; HDC_FLASH_E_RANGE if the geometry is unusable (page_size not a
 * multiple of the write unit, no pages, too big) or an existing file is not a regular file of
 * exactly page_size * page_count bytes (it is left untouched: it may be another geometry's
 * store); HDC_FLASH_E_IO if the file cannot be opened or created (errno kept). A reason is
 * printed on stderr on failure. */
int hdc_flash_file_open(hdc_flash_file *ff, hdc_flash *flash, const char *path,
                        uint32_t page_size, uint32_t page_count);

/* Power-cut tests only (boot_cut.h): the state a cut during an op leaves, written straight to
 * the file and synced, modelled as ram_flash.h models it. tear_erase: the first half of the
 * page erased, each byte of the second half old | noise. tear_program (an op the medium would
 * take: aligned, over erased bytes): the first half of its write units written, the unit in
 * flight old & noise, the rest untouched. The noise is a hash of the address: a failing case
 * replays exactly. HDC_FLASH_OK or the error the op itself would give. */
int hdc_flash_file_tear_erase(hdc_flash_file *ff, uint32_t page);
int hdc_flash_file_tear_program(hdc_flash_file *ff, uint32_t offset, const uint8_t *src,
                                uint32_t len);

/* Closes the file (safe on a closed or failed-to-open medium). */
void hdc_flash_file_close(hdc_flash_file *ff);

#endif
