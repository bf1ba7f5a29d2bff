/* The bootloader's UDS profile (design 4.2, bootloader column): the UDS server's ops wired to
 * the download state machine (boot_update.h) and the security access check (boot_security.h).
 *
 * Served: DSC 01/02/03, ECUReset 01/03, SecurityAccess 01/02 (seed = 16 random bytes from
 * the port || UID || hardware id; key = the service key's Ed25519 signature), RoutineControl
 * start FF00 (erase, ALFID 0x44 + address + size) and FF01 (check), RequestDownload,
 * TransferData, RequestTransferExit, ReadDataByIdentifier (F180 bootloader version, F186,
 * F189 version string of the image the decision boots or 32 NULs, F191, F18C, FD00, FD01),
 * TesterPresent. Session, security, counter and functional rules: uds_server.h; address,
 * size, order and image checks: boot_update.h.
 *
 * Use (both ports): hdc_boot_power_on -> hdc_boot_update_init on its decision ->
 * hdc_boot_uds_init; then per pass: receive every frame, poll once, pop frames while the TX
 * queue has room. The listen window before a boot (design 3.2 step 3): run passes for 100 ms
 * and stay if hdc_boot_uds_session() became PROGRAMMING. */
#ifndef HDC_BOOT_UDS_H
#define HDC_BOOT_UDS_H

#include <stdbool.h>
#include <stdint.h>

#include "boot_decide.h"
#include "boot_image.h"
#include "boot_security.h"
#include "boot_state_did.h"
#include "boot_update.h"
#include "isotp.h"
#include "uds_server.h"

enum {
    HDC_BOOT_UDS_TX_BYTES = 256   /* the longest answer: all seven DIDs in one request, 149 B */
};

/* What the port provides. */
typedef struct {
    /* len random bytes for a seed (STM32 RNG, getrandom natively); false if the RNG failed
     * (its health check): the seed is refused with 0x22. Required. */
    bool (*random)(void *ctx, uint8_t *dst, uint32_t len);
    /* ECUReset answered: reset now (STM32 SYSRESETREQ; native: exec hdc-boot). Required. */
    void (*reset)(void *ctx);
    /* S3 expired (the server is back in the default session, the download aborted): a port
     * that entered on request may reset to boot its image (design section 5). Optional. */
    void (*session_timeout)(void *ctx);
    void *ctx;
} hdc_boot_uds_port;

typedef struct {
    hdc_boot_uds_port port;
    hdc_boot_update *update;              /* initialised on `decision` (hdc_boot_update_init) */
    const hdc_boot_config *boot_cfg;      /* hardware id and keys (F191, FD01, the unlock key) */
    hdc_boot_decision decision;           /* of this power-on (FD00, F189) */
    hdc_boot_slot_info slots[2];          /* what hdc_boot_power_on found */
    bool programming;                     /* entered on request: start in the programming session */
    uint8_t boot_version[HDC_UDS_VERSION_BYTES];  /* F180, ASCII NUL-padded */
    uint8_t serial[HDC_BOOT_UID_BYTES];   /* F18C and the seed: the device UID */
} hdc_boot_uds_config;

typedef struct {
    hdc_uds_server server;
    hdc_uds_ops ops;                      /* the server's ops point here (see uds_server.h) */
    hdc_boot_uds_config cfg;
    hdc_boot_state_record state;          /* FD00, kept up to date by erase, exit and check */
    uint8_t key_fingerprints[HDC_UDS_KEYS_BYTES];
    uint8_t seed[HDC_BOOT_SEED_BYTES];    /* the last seed handed out (server: seed_issued) */
    uint8_t rx_buf[HDC_ISOTP_MAX_MESSAGE];
    uint8_t tx_buf[HDC_BOOT_UDS_TX_BYTES];
} hdc_boot_uds;

/* False if a required hook, the update object or boot_cfg is missing, or the server refuses
 * its configuration. now_ms starts the 1 s power-on delay of security access. */
bool hdc_boot_uds_init(hdc_boot_uds *bu, const hdc_boot_uds_config *cfg, uint32_t now_ms);

/* Frames in and out, and the pass (see uds_server.h). */
bool hdc_boot_uds_receive(hdc_boot_uds *bu, const hdc_isotp_frame *frame, uint32_t now_ms);
void hdc_boot_uds_poll(hdc_boot_uds *bu, uint32_t now_ms);
bool hdc_boot_uds_pop_frame(hdc_boot_uds *bu, uint32_t now_ms, hdc_isotp_frame *out);

/* The active session (hdc_uds_session). */
uint8_t hdc_boot_uds_session(const hdc_boot_uds *bu);

#endif
