/* The download state machine of the bootloader (design 3.3 and 4.4): erase -> request download
 * -> transfer data blocks -> request transfer exit (verify V, header H, commit I), and the
 * check routine. Each call returns a UDS negative response code (ISO 14229-1), 0 = positive.
 *
 * The UDS server above it (boot_uds.c) checks session, security access (0x33), message
 * lengths, and the TransferData block counter (0x73, and a repeated block is answered there
 * without calling block() again); this module checks everything about addresses, sizes,
 * order of steps and the image itself:
 *   erase(address, size)   0x31 outside the target slot (the protected slot, bootloader, store
 *                          included); 0x72 flash error. Aborts an open download.
 *   begin(address, size)   0x31 address != target base or size not 513..212,992;
 *                          0x70 [address, address + size) not erased by an erase() since the
 *                          last programming; 0x22 a download is already open.
 *   block(data, len)       0x24 no download open; 0x13 len 0; 0x71 more than announced
 *                          (download aborted); 0x31 the header (checked as soon as its first
 *                          192 bytes are in) is for another board or slot, has a length that
 *                          does not match the announced size, an unknown key or a bad
 *                          signature (download aborted, nothing was programmed); 0x72 flash.
 *   end()                  0x24 no download open, or fewer bytes than announced (the download
 *                          stays open); 0x72 payload hash read back from flash != header
 *                          (download aborted: erase again), or a flash error; then header (H)
 *                          and the installed mark (I) with the next install sequence.
 *   check(&status)         FF01: re-classifies the target from flash; status 0 = installed
 *                          candidate, else the hdc_boot_reason. Always positive.
 * The header area of the image (its first 512 bytes) stays in RAM until end(); payload bytes
 * are programmed as they come, in whole write units (a partial unit waits for the next
 * block or for end(), where it is padded with 0xFF).
 *
 * Long operations in steps. Erasing a whole slot is 104 pages of 22-40 ms on the STM32G474
 * (2.3-4.2 s, close to P2*server = 5 s), and one call that long starves the port's watchdog
 * feeding and its CAN reception; the read-back hash of end() and the check read up to
 * 212,480 B. So each has a step-wise form, driven by the UDS server's poll (boot_uds.c):
 *   erase_start(address, size)  the checks of erase() (0x31, 0x22), or HDC_BOOT_NRC_PENDING
 *                               with the erase queued (nothing erased yet);
 *   end_start()                 the checks of end() (0x24) and the last partial unit
 *                               programmed (0x72), or PENDING with the read-back hash queued;
 *   check_start()               PENDING with the re-classification of the target queued;
 *   step()                      one page erased (the header page first, as erase() does), or
 *                               one hash chunk (HDC_BOOT_UPDATE_HASH_STEP bytes) read, or one
 *                               final verification (end: the hash compared, the signature
 *                               checked again, then H and I; check: the header's signature,
 *                               later the installed mark); PENDING while work remains, then
 *                               the NRC the blocking call returns (check: its status byte in
 *                               op_status; its steps reach hdc_boot_classify's verdict with
 *                               the same public checks, which tests/boot compares state by
 *                               state).
 * The blocking calls are start + steps in a loop: the same flash operations in the same
 * order, so the power-cut argument (design 3.3) holds for both. Every other call (erase,
 * begin, block, end, check, abort, a new start) first cancels an operation in progress: a
 * cancelled erase leaves nothing counted as erased (begin answers 0x70 until an erase
 * completes), a cancelled end leaves the download open with all its bytes (end again
 * re-hashes). */
#ifndef HDC_BOOT_UPDATE_H
#define HDC_BOOT_UPDATE_H

#include <stdbool.h>
#include <stdint.h>

#include "boot_decide.h"
#include "boot_image.h"
#include "boot_map.h"
#include "boot_slots.h"
#include "flash.h"

/* The NRCs this module returns (ISO 14229-1 values). */
enum {
    HDC_BOOT_NRC_POSITIVE = 0x00,
    HDC_BOOT_NRC_INCORRECT_LENGTH = 0x13,
    HDC_BOOT_NRC_CONDITIONS_NOT_CORRECT = 0x22,
    HDC_BOOT_NRC_REQUEST_SEQUENCE_ERROR = 0x24,
    HDC_BOOT_NRC_REQUEST_OUT_OF_RANGE = 0x31,
    HDC_BOOT_NRC_UPLOAD_DOWNLOAD_NOT_ACCEPTED = 0x70,
    HDC_BOOT_NRC_TRANSFER_DATA_SUSPENDED = 0x71,
    HDC_BOOT_NRC_GENERAL_PROGRAMMING_FAILURE = 0x72,
    HDC_BOOT_NRC_PENDING = 0x78            /* responsePending: the operation goes on (step()) */
};

enum {
    HDC_BOOT_UPDATE_HASH_STEP = 4096       /* bytes hashed per step: ~1 ms at 170 MHz */
};

/* The long operation in progress (step() advances it). */
typedef enum {
    HDC_BOOT_UPDATE_OP_NONE = 0,
    HDC_BOOT_UPDATE_OP_ERASE = 1,
    HDC_BOOT_UPDATE_OP_END = 2,
    HDC_BOOT_UPDATE_OP_CHECK = 3
} hdc_boot_update_op;

typedef enum {
    HDC_BOOT_UPDATE_IDLE = 0,      /* nothing open (maybe an erased range) */
    HDC_BOOT_UPDATE_DOWNLOADING = 1,
    HDC_BOOT_UPDATE_INSTALLED = 2  /* end() committed: the target is a fresh candidate */
} hdc_boot_update_state;

typedef struct {
    const hdc_flash *flash;
    const hdc_boot_config *cfg;
    hdc_boot_slot_writer writer;   /* on the target slot */
    hdc_boot_slot target;
    hdc_boot_slot protected_slot;
    uint32_t next_sequence;        /* install sequence the commit writes: newest + 1 */
    hdc_boot_update_state state;
    bool erased;                   /* [0, erased_len) of the target erased, nothing programmed since */
    uint32_t erased_len;
    uint32_t size;                 /* announced by begin(): header area + payload */
    uint32_t received;
    bool header_checked;
    uint8_t header_area[HDC_BOOT_HEADER_AREA_BYTES];
    hdc_boot_header header;
    uint8_t unit[HDC_BOOT_WRITE_UNIT];   /* a partial write unit waiting for its next bytes */
    uint32_t unit_fill;
    hdc_boot_reason last_refusal;  /* why the last image was refused (DID FD00), OK if none */
    /* the long operation in progress (see "Long operations in steps" above) */
    hdc_boot_update_op op;
    uint8_t op_phase;              /* where in op: its own step sequence */
    uint8_t op_status;             /* check: FF01's status byte, once step() returned 0 */
    uint32_t op_next;              /* erase: next page (slot-relative); hash: bytes done */
    uint32_t op_last;              /* erase: last page (slot-relative) */
    uint32_t op_end;               /* erase: what erased_len becomes once it completes */
    uint32_t op_hash_len;          /* bytes to hash (the payload length) */
    hdc_boot_sha256_ctx op_hash;
    hdc_boot_header op_header;     /* check: the target's header as read from flash */
} hdc_boot_update;

/* Ready for a download into d->target, with the slots d was taken on. False if the medium does
 * not fit the map or d has no target. */
bool hdc_boot_update_init(hdc_boot_update *u, const hdc_flash *flash, const hdc_boot_config *cfg,
                          const hdc_boot_decision *d, const hdc_boot_slot_info slots[2]);

uint8_t hdc_boot_update_erase(hdc_boot_update *u, uint32_t address, uint32_t size);
uint8_t hdc_boot_update_begin(hdc_boot_update *u, uint32_t address, uint32_t size);
uint8_t hdc_boot_update_block(hdc_boot_update *u, const uint8_t *data, uint32_t len);
uint8_t hdc_boot_update_end(hdc_boot_update *u);
uint8_t hdc_boot_update_check(hdc_boot_update *u, uint8_t *status);

/* Drop an open download (session left, S3 expired, ECU reset): nothing more is written; a
 * new download needs a new erase if anything was programmed. */
void hdc_boot_update_abort(hdc_boot_update *u);

/* The step-wise forms (see "Long operations in steps" above). */
uint8_t hdc_boot_update_erase_start(hdc_boot_update *u, uint32_t address, uint32_t size);
uint8_t hdc_boot_update_end_start(hdc_boot_update *u);
uint8_t hdc_boot_update_check_start(hdc_boot_update *u);
uint8_t hdc_boot_update_step(hdc_boot_update *u);

/* The operation in progress (NONE when idle). */
hdc_boot_update_op hdc_boot_update_busy(const hdc_boot_update *u);

#endif
