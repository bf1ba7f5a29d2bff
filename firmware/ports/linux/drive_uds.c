/* The application's UDS on Linux (see drive_uds.h). */
#define _POSIX_C_SOURCE 200809L
#include "drive_uds.h"

#include <errno.h>
#include <stdio.h>
#include <string.h>

#include "boot_crypto.h"
#include "boot_ids.h"
#include "boot_image.h"
#include "boot_keys.h"
#include "boot_map.h"
#include "socketcan.h"

enum {
    FLASH_PAGE_BYTES = 2048, /* the 512 KiB map in 2 KiB pages, as hdc-boot opens it */
    FLASH_PAGES = 256,
    FINGERPRINT_BYTES = 8
};

static bool uds_port_active(void *ctx)
{
    const hdc_drive_uds *u = (const hdc_drive_uds *)ctx;
    return (u->drive != NULL)
           && ((u->drive->state == HDC_DRIVE_ARMED) || (u->drive->state == HDC_DRIVE_RUNNING));
}

static void uds_port_enter_bootloader(void *ctx)
{
    hdc_drive_uds *u = (hdc_drive_uds *)ctx;
    u->programming_requested = true; /* acted on by the loop, between passes */
}

static void uds_port_reset(void *ctx)
{
    hdc_drive_uds *u = (hdc_drive_uds *)ctx;
    u->reset_requested = true;
}

static uint32_t ms_of(long long now_ns)
{
    const long long ms = now_ns / 1000000LL;
    return (uint32_t)ms; /* a wrapping millisecond counter, as the server wants */
}

/* The running slot's header (F189, and a check that it is the image hdc-boot said). */
static int read_header(hdc_drive_uds *u, hdc_boot_header *h)
{
    uint8_t bytes[HDC_BOOT_HEADER_BYTES];
    uint32_t offset = 0U;
    if (!hdc_boot_map_offset(hdc_boot_map_slot_base(u->args.slot), &offset)
        || (u->flash.ops->read(u->flash.ctx, offset, bytes, (uint32_t)sizeof(bytes)) != (int)HDC_FLASH_OK)
        || (hdc_boot_header_parse(bytes, (uint32_t)sizeof(bytes), h) != HDC_BOOT_OK)) {
        return -1;
    }
    return 0;
}

int hdc_drive_uds_open(hdc_drive_uds *u, const hdc_boot_args *args, uint32_t confirm_cycles,
                       long long period_ns, const hdc_drive *drive, long long now_ns)
{
    hdc_app_uds_config cfg;
    hdc_boot_header h;
    uint8_t digest[HDC_BOOT_SHA256_BYTES];
    const hdc_boot_keys *keys = hdc_boot_built_in_keys();
    (void)memset(u, 0, sizeof(*u));
    u->file.fd = -1;
    u->args = *args;
    if (!args->booted) {
        return 0;
    }
    if (hdc_flash_file_open(&u->file, &u->flash, args->flash_path, FLASH_PAGE_BYTES, FLASH_PAGES)
        != (int)HDC_FLASH_OK) {
        (void)fprintf(stderr, "hdc-drive: cannot open the boot flash %s\n", args->flash_path);
        return -1;
    }
    hdc_boot_cut_wrap(&u->cut, &u->flash, &u->file, args->cut_after_ops, args->cut_tear,
                      args->flash_trace);
    if (read_header(u, &h) != 0) {
        (void)fprintf(stderr, "hdc-drive: slot %c of %s holds no image header\n",
                (args->slot == HDC_BOOT_SLOT_B) ? 'B' : 'A', args->flash_path);
        hdc_flash_file_close(&u->file);
        return -1;
    }
    (void)memset(&cfg, 0, sizeof(cfg));
    cfg.port.drive_active = uds_port_active;
    cfg.port.enter_bootloader = uds_port_enter_bootloader;
    cfg.port.reset = uds_port_reset;
    cfg.port.ctx = u;
    if (args->boot_version != NULL) { /* NUL-padded, not NUL-terminated if 32 long */
        const size_t n = strlen(args->boot_version);
        (void)memcpy(cfg.info.boot_version, args->boot_version,
                     (n < sizeof(cfg.info.boot_version)) ? n : sizeof(cfg.info.boot_version));
    }
    (void)memcpy(cfg.info.sw_version, h.version, sizeof(cfg.info.sw_version));
    cfg.info.hardware_id = (uint32_t)HDC_BOOT_HW_LINUX_X86_64;
    hdc_boot_native_uid(cfg.info.serial);
    cfg.info.boot_state = args->state;
    hdc_boot_sha256(keys->image_key[0], (uint32_t)HDC_BOOT_ED25519_KEY_BYTES, digest);
    (void)memcpy(cfg.info.key_fingerprints, digest, (size_t)FINGERPRINT_BYTES);
    hdc_boot_sha256(keys->service_key, (uint32_t)HDC_BOOT_ED25519_KEY_BYTES, digest);
    (void)memcpy(&cfg.info.key_fingerprints[FINGERPRINT_BYTES], digest, (size_t)FINGERPRINT_BYTES);
    cfg.flash = &u->flash;
    cfg.confirm_cycles = confirm_cycles;
    u->drive = drive;
    u->period_ns = (period_ns > 0) ? period_ns : 1000000LL;
    u->last_cycle_ns = now_ns;
    u->last_tx_ns = now_ns;
    if (!hdc_app_uds_init(&u->app, &cfg, ms_of(now_ns))) {
        (void)fprintf(stderr, "hdc-drive: the application UDS server refused its configuration\n");
        hdc_flash_file_close(&u->file);
        return -1;
    }
    u->on = true;
    (void)fprintf(stderr, "hdc-drive: image %.32s in slot %c, started by hdc-boot; UDS on 0x7E0/0x7E8\n",
            (const char *)h.version, (args->slot == HDC_BOOT_SLOT_B) ? 'B' : 'A');
    return 0;
}

bool hdc_drive_uds_frame(hdc_drive_uds *u, const hdc_can_frame *f, long long now_ns)
{
    hdc_isotp_frame in;
    if (!u->on || ((f->id != (uint32_t)HDC_UDS_PHYSICAL_ID) && (f->id != (uint32_t)HDC_UDS_FUNCTIONAL_ID))) {
        return false;
    }
    in.id = f->id;
    in.dlc = f->dlc;
    (void)memcpy(in.data, f->data, sizeof(in.data));
    (void)hdc_app_uds_receive(&u->app, &in, ms_of(now_ns));
    return true;
}

/* One pass and at most one frame out. */
static int pass(hdc_drive_uds *u, int fd, long long now_ns)
{
    hdc_isotp_frame tx;
    hdc_app_uds_poll(&u->app, ms_of(now_ns));
    if (hdc_app_uds_pop_frame(&u->app, ms_of(now_ns), &tx)) {
        hdc_can_frame f;
        f.id = tx.id;
        f.dlc = tx.dlc;
        (void)memcpy(f.data, tx.data, sizeof(f.data));
        u->last_tx_ns = now_ns;
        if ((hdc_socketcan_write(fd, &f) != 0) && (errno != ENOBUFS) && (errno != EAGAIN)) {
            perror("hdc-drive: write");
            return -1;
        }
    }
    return 0;
}

int hdc_drive_uds_after_cycle(hdc_drive_uds *u, int fd, long long now_ns)
{
    if (!u->on) {
        return 0;
    }
    u->last_cycle_ns = now_ns;
    if (hdc_app_uds_cycle_taken(&u->app)) {
        (void)fprintf(stderr, "hdc-drive: confirmed the image in slot %c (%s)\n",
                (u->args.slot == HDC_BOOT_SLOT_B) ? 'B' : 'A',
                (u->app.confirm_result == (int)HDC_FLASH_OK) ? "mark written" : "mark write FAILED");
    }
    return pass(u, fd, now_ns);
}

int hdc_drive_uds_between(hdc_drive_uds *u, int fd, long long now_ns)
{
    if (!u->on || ((now_ns - u->last_cycle_ns) < (2 * u->period_ns))
        || ((now_ns - u->last_tx_ns) < u->period_ns)) {
        return 0;
    }
    return pass(u, fd, now_ns);
}

long long hdc_drive_uds_wait_ns(const hdc_drive_uds *u)
{
    if (!u->on || hdc_uds_server_idle(&u->app.server)) {
        return -1;
    }
    return u->period_ns;
}

bool hdc_drive_uds_reset_due(const hdc_drive_uds *u)
{
    return u->on && (u->reset_requested || u->programming_requested);
}

int hdc_drive_uds_reset(hdc_drive_uds *u, const char *ifname, int argc, char *const argv[])
{
    const int32_t left = hdc_boot_cut_left(&u->cut);
    hdc_flash_file_close(&u->file);
    return hdc_boot_args_reset(&u->args, ifname, u->programming_requested, left, argc, argv);
}
