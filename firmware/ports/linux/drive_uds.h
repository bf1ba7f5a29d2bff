/* The application's UDS on Linux (hdc-drive, and the probe image of the tests): B's portable
 * profile (firmware/boot/app_uds.h) wired to the bus, the clock, the flash file and the reset
 * into hdc-boot. Active only when hdc-boot started the image (boot_args.h); otherwise every
 * call is a no-op and the drive runs exactly as before.
 *
 * The TX rule (design 4.1): at most one UDS frame per joint cycle, right after that cycle's
 * frames (hdc_drive_uds_after_cycle), so a diagnostic answer never queues ahead of a
 * TORQUE_CMD. While no cycle is run (no SYNC taken for two joint periods: the drive has no
 * cycle master) the frames go out one per joint period all the same (hdc_drive_uds_between),
 * so an idle drive answers too. The drive never leaves ARMED/RUNNING for a request: app_uds
 * refuses DSC 02 and ECUReset then (0x22), and checks again before it asks for the reset. */
#ifndef HDC_DRIVE_UDS_H
#define HDC_DRIVE_UDS_H

#include <stdbool.h>
#include <stdint.h>

#include "app_uds.h"
#include "boot_args.h"
#include "boot_cut.h"
#include "drive.h"
#include "flash_file.h"

typedef struct {
    bool on;                       /* started by hdc-boot */
    hdc_boot_args args;
    hdc_flash_file file;           /* the 512 KiB flash file: the running slot's header, marks */
    hdc_flash flash;               /* the file, through the power-cut counter */
    hdc_boot_cut cut;
    hdc_app_uds app;
    const hdc_drive *drive;        /* whose state refuses a reset (NULL: none, the probe) */
    long long period_ns;           /* one joint period */
    long long last_cycle_ns;       /* the last cycle taken */
    long long last_tx_ns;          /* the last UDS frame sent */
    bool reset_requested;          /* ECUReset answered */
    bool programming_requested;    /* DSC 02 answered */
} hdc_drive_uds;

/* Opens the UDS side for an image started by hdc-boot (args->booted; else u->on stays false
 * and 0 is returned): the flash file, the running slot's header (F189), the DIDs, the confirm
 * counter (confirm_cycles taken SYNCs); drive: the drive whose ARMED/RUNNING refuses DSC 02 and
 * ECUReset (NULL: no drive, never refused). -1 with a message on stderr if the flash file or the
 * slot's header cannot be used. */
int hdc_drive_uds_open(hdc_drive_uds *u, const hdc_boot_args *args, uint32_t confirm_cycles,
                       long long period_ns, const hdc_drive *drive, long long now_ns);

/* A received frame: true if it was a UDS one (taken here; the drive need not see it). */
bool hdc_drive_uds_frame(hdc_drive_uds *u, const hdc_can_frame *f, long long now_ns);

/* After a cycle's frames left: count the taken SYNC (confirm), then one UDS pass and at most
 * one frame. 0, or -1 on a bus write error. */
int hdc_drive_uds_after_cycle(hdc_drive_uds *u, int fd, long long now_ns);

/* Between cycles: a UDS pass and at most one frame, if no cycle was taken for two joint
 * periods and the last frame left a period ago. 0, or -1 on a bus write error. */
int hdc_drive_uds_between(hdc_drive_uds *u, int fd, long long now_ns);

/* How long the caller may wait for a frame before calling hdc_drive_uds_between again:
 * a joint period while the server has something to do, else -1 (no limit). */
long long hdc_drive_uds_wait_ns(const hdc_drive_uds *u);

/* An ECU reset or DSC 02 was answered: the caller stops the drive (zero torque) and calls
 * hdc_drive_uds_reset. */
bool hdc_drive_uds_reset_due(const hdc_drive_uds *u);

/* Exec hdc-boot (same PID, same bus descriptor). Only returns on failure: -1. */
int hdc_drive_uds_reset(hdc_drive_uds *u, const char *ifname, int argc, char *const argv[]);

#endif
