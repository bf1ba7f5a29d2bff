/* hdc-boot: the bootloader as a Linux process (design 3.2, "Native"), on the portable core of
 * firmware/boot.
 *
 *   hdc-boot --interface IF --flash FILE [--programming] [--listen-ms MS] [-- IMAGE ARGS...]
 *
 * At every start (a power-on, or an exec by the running image: an ECU reset) it classifies both
 * slots of the 512 KiB flash file, decides (writing the tried mark before a trial boot), listens
 * --listen-ms for DiagnosticSessionControl programming, then starts the slot's image: the
 * payload is copied from the flash file into a sealed memfd, hashed again there (what runs is
 * what was verified: a later change of the file cannot reach it) and fexecve()d in this very
 * process with the image's arguments plus the --boot-* ones (boot_args.h). The bus descriptor
 * (a SocketCAN socket, or a frame pipe fd:N) is inherited across the exec. With no image to
 * boot, with --programming, or after DSC 02 in the window, it stays and serves UDS (the
 * bootloader profile, boot_uds.h) until an ECU reset or, when it was entered on request, until
 * S3 expires; both are an exec of hdc-boot itself.
 *
 * Tests: --decide-only prints what a boot would decide (JSON on stdout) and writes nothing;
 * --cut-after-ops N [--cut-tear] cuts the power (SIGKILL) at flash op N+1 (boot_cut.h); the
 * count continues in the image and in the next exec. --flash-trace logs every flash op. */
#define _GNU_SOURCE /* memfd_create, fexecve, ppoll, getrandom */
#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <poll.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/random.h>
#include <time.h>
#include <unistd.h>

#include "boot_args.h"
#include "boot_cut.h"
#include "boot_decide.h"
#include "boot_ids.h"
#include "boot_image.h"
#include "boot_keys.h"
#include "boot_map.h"
#include "boot_uds.h"
#include "boot_update.h"
#include "flash_file.h"
#include "socketcan.h"

#ifndef HDC_BOOT_NATIVE_VERSION
#define HDC_BOOT_NATIVE_VERSION "0.1.0"
#endif

enum {
    FLASH_PAGE_BYTES = 2048,   /* the STM32G474's pages with DBANK = 1: 256 x 2 KiB = 512 KiB */
    FLASH_PAGES = 256,
    COPY_CHUNK = 4096,
    LISTEN_MS_DEFAULT = 100,
    EXE_PATH_BYTES = 4096
};

typedef struct {
    const char *ifname;
    const char *flash_path;
    bool programming;
    bool decide_only;
    long listen_ms;
    int32_t cut_after_ops;
    bool cut_tear;
    bool flash_trace;
    int image_argc;            /* the image's own arguments: argv after "--" */
    char **image_argv;
} boot_options;

/* Everything hdc-boot holds; one static instance (large: the ISO-TP buffer). */
typedef struct {
    boot_options o;
    char self_exe[EXE_PATH_BYTES];
    hdc_flash_file file;
    hdc_flash flash;           /* the file, wrapped by the power-cut counter */
    hdc_boot_cut cut;
    hdc_boot_config cfg;
    hdc_boot_slot_info slots[2];
    hdc_boot_decision decision;
    hdc_boot_update update;
    hdc_boot_uds uds;
    int bus;
    bool reset_requested;
    bool timeout_reset;        /* S3 expired in a session entered on request */
} boot_state;

static uint32_t now_ms(void)
{
    struct timespec ts;
    (void)clock_gettime(CLOCK_MONOTONIC, &ts);
    return (uint32_t)(((uint64_t)ts.tv_sec * 1000U) + ((uint64_t)ts.tv_nsec / 1000000U));
}

static const char *slot_name(hdc_boot_slot s)
{
    if (s == HDC_BOOT_SLOT_A) {
        return "A";
    }
    return (s == HDC_BOOT_SLOT_B) ? "B" : "none";
}

static const char *rule_name(hdc_boot_rule r)
{
    switch (r) {
    case HDC_BOOT_RULE_CONFIRMED:
        return "confirmed";
    case HDC_BOOT_RULE_TRIAL:
        return "trial";
    case HDC_BOOT_RULE_ROLLBACK:
        return "rollback";
    case HDC_BOOT_RULE_DEGRADED:
        return "degraded";
    default:
        return "no-image";
    }
}

static const char *class_name(hdc_boot_class c)
{
    switch (c) {
    case HDC_BOOT_EMPTY:
        return "empty";
    case HDC_BOOT_DAMAGED:
        return "damaged";
    case HDC_BOOT_FOREIGN:
        return "foreign";
    default:
        return "valid";
    }
}

/* ------------------------------------------------------------------ the port's hooks */

static bool boot_port_random(void *ctx, uint8_t *dst, uint32_t len)
{
    uint32_t done = 0U;
    (void)ctx;
    while (done < len) {
        const ssize_t n = getrandom(&dst[done], (size_t)len - (size_t)done, 0U);
        if (n < 0) {
            if (errno == EINTR) {
                continue;
            }
            return false;
        }
        done += (uint32_t)n;
    }
    return true;
}

static void boot_port_reset(void *ctx)
{
    boot_state *b = (boot_state *)ctx;
    b->reset_requested = true; /* done in the loop, once the answer is on the bus */
}

static void boot_port_session_timeout(void *ctx)
{
    boot_state *b = (boot_state *)ctx;
    /* entered on request with an image to go back to: S3 ends the visit (design section 5) */
    if (b->o.programming && (b->decision.boot != HDC_BOOT_SLOT_NONE)) {
        b->timeout_reset = true;
    }
}

/* ------------------------------------------------------------------ options */

static bool boot_parse_long(const char *text, long *value)
{
    char *end = NULL;
    errno = 0;
    *value = strtol(text, &end, 10);
    return (errno == 0) && (end != text) && (*end == '\0');
}

static void boot_print_help(void)
{
    (void)fputs(
        "usage: hdc-boot --flash FILE [--interface IF] [--programming] [--listen-ms MS]\n"
        "                [--decide-only] [--cut-after-ops N [--cut-tear]] [--flash-trace]\n"
        "                [-- IMAGE ARGS...]\n"
        "\n"
        "The drive's bootloader as a Linux process: it boots the newest verified, signed image of\n"
        "the two slots in FILE (the STM32G474's 512 KiB flash map, 256 x 2 KiB pages, created\n"
        "erased if missing; `python -m host.flash.factory` writes a first image), or serves UDS\n"
        "on ISO-TP (0x7E0 / 0x7E8, functional 0x7DF) to be flashed (`hdcon flash IMAGE`).\n"
        "\n"
        "  --interface IF       SocketCAN interface (default vcan0), or fd:N, an inherited\n"
        "                       AF_UNIX SOCK_SEQPACKET socket carrying struct can_frame records.\n"
        "  --flash FILE         the flash file (required).\n"
        "  --programming        start in the programming session (DSC 02 from the image): stay\n"
        "                       until an ECU reset, or until S3 (5 s without a request) expires.\n"
        "  --listen-ms MS       before a boot, listen this long for DSC 02 (default 100).\n"
        "  --decide-only        print the boot decision and both slots as JSON, write nothing.\n"
        "  --cut-after-ops N    tests: after N flash erase/program ops, cut the power (SIGKILL)\n"
        "                       at the next one; --cut-tear leaves that op torn. The count goes\n"
        "                       on in the image started and in every exec of this power-on.\n"
        "  --flash-trace        one line per flash op on stderr.\n"
        "  -- IMAGE ARGS        the image's own arguments (hdc-drive's: --store, --mode, ...).\n"
        "\n"
        "Exit status: 0 after --decide-only or --help; 2 on a bad option, flash file or\n"
        "interface; 1 on a bus error. Booting an image replaces this process (same PID).\n",
        stdout);
}

static int boot_parse(int argc, char **argv, boot_options *o)
{
    int i;
    o->ifname = "vcan0";
    o->flash_path = NULL;
    o->programming = false;
    o->decide_only = false;
    o->listen_ms = LISTEN_MS_DEFAULT;
    o->cut_after_ops = -1;
    o->cut_tear = false;
    o->flash_trace = false;
    o->image_argc = 0;
    o->image_argv = NULL;
    for (i = 1; i < argc; ++i) {
        const char *a = argv[i];
        const char *v = ((i + 1) < argc) ? argv[i + 1] : NULL;
        long n = 0;
        if ((strcmp(a, "--help") == 0) || (strcmp(a, "-h") == 0)) {
            return 1;
        }
        if (strcmp(a, "--") == 0) {
            o->image_argc = argc - (i + 1);
            o->image_argv = &argv[i + 1];
            break;
        }
        if (strcmp(a, "--programming") == 0) {
            o->programming = true;
            continue;
        }
        if (strcmp(a, "--decide-only") == 0) {
            o->decide_only = true;
            continue;
        }
        if (strcmp(a, "--cut-tear") == 0) {
            o->cut_tear = true;
            continue;
        }
        if (strcmp(a, "--flash-trace") == 0) {
            o->flash_trace = true;
            continue;
        }
        if (v == NULL) {
            (void)fprintf(stderr, "hdc-boot: %s needs a value\n", a);
            return -1;
        }
        if (strcmp(a, "--interface") == 0) {
            o->ifname = v;
        } else if (strcmp(a, "--flash") == 0) {
            o->flash_path = v;
        } else if (strcmp(a, "--listen-ms") == 0) {
            if (!boot_parse_long(v, &o->listen_ms) || (o->listen_ms < 0) || (o->listen_ms > 60000L)) {
                (void)fprintf(stderr, "hdc-boot: --listen-ms needs 0..60000, not '%s'\n", v);
                return -1;
            }
        } else if (strcmp(a, "--cut-after-ops") == 0) {
            if (!boot_parse_long(v, &n) || (n < -1L) || (n > 0x7FFFFFFFL)) {
                (void)fprintf(stderr, "hdc-boot: --cut-after-ops needs a whole number >= -1, not '%s'\n", v);
                return -1;
            }
            o->cut_after_ops = (int32_t)n;
        } else {
            (void)fprintf(stderr, "hdc-boot: unknown option %s (try --help)\n", a);
            return -1;
        }
        ++i;
    }
    if (o->flash_path == NULL) {
        (void)fprintf(stderr, "hdc-boot: --flash FILE is required\n");
        return -1;
    }
    return 0;
}

/* ------------------------------------------------------------------ decide-only */

static void print_version_json(const hdc_boot_slot_info *s)
{
    uint32_t i;
    (void)fputs("\"", stdout);
    for (i = 0U; s->header_parsed && (i < (uint32_t)HDC_BOOT_VERSION_BYTES); ++i) {
        const uint8_t c = s->header.version[i];
        if (c == 0U) {
            break;
        }
        (void)fputc(((c >= 0x20U) && (c < 0x7FU) && (c != (uint8_t)'"') && (c != (uint8_t)'\\'))
                        ? (int)c : (int)'?', stdout);
    }
    (void)fputs("\"", stdout);
}

static void print_decision_json(const hdc_boot_decision *d, const hdc_boot_slot_info slots[2])
{
    uint32_t i;
    (void)printf("{\"rule\": \"%s\", \"boot\": \"%s\", \"protected\": \"%s\", \"target\": \"%s\", "
                 "\"rolled_back_from\": \"%s\", \"write_tried\": %s, \"slots\": {",
            rule_name(d->rule), slot_name(d->boot), slot_name(d->protected_slot),
            slot_name(d->target), slot_name(d->rolled_back_from), d->write_tried ? "true" : "false");
    for (i = 0U; i < 2U; ++i) {
        const hdc_boot_slot_info *s = &slots[i];
        (void)printf("%s\"%s\": {\"class\": \"%s\", \"reason\": %d, \"candidate\": %s, "
                     "\"tried\": %s, \"confirmed\": %s, \"sequence\": %lu, \"version_code\": %lu, "
                     "\"version\": ",
                (i == 0U) ? "" : ", ", (i == 0U) ? "A" : "B", class_name(s->cls), (int)s->reason,
                s->candidate ? "true" : "false", s->tried ? "true" : "false",
                s->confirmed ? "true" : "false", (unsigned long)s->sequence,
                (unsigned long)(s->header_parsed ? s->header.version_code : 0U));
        print_version_json(s);
        (void)fputs("}", stdout);
    }
    (void)fputs("}}\n", stdout);
}

/* ------------------------------------------------------------------ resets and the jump */

/* An ECU reset: hdc-boot again, same PID, without --programming (cut count carried on). */
static void reset_into_boot(const boot_state *b)
{
    hdc_boot_argv v;
    int i;
    const int32_t left = hdc_boot_cut_left(&b->cut);
    hdc_boot_argv_init(&v);
    hdc_boot_argv_add(&v, b->self_exe);
    hdc_boot_argv_add(&v, "--interface");
    hdc_boot_argv_add(&v, b->o.ifname);
    hdc_boot_argv_add(&v, "--flash");
    hdc_boot_argv_add(&v, b->o.flash_path);
    if (left >= 0) {
        (void)snprintf(v.number, sizeof(v.number), "%ld", (long)left);
        hdc_boot_argv_add(&v, "--cut-after-ops");
        hdc_boot_argv_add(&v, v.number);
        if (b->o.cut_tear) {
            hdc_boot_argv_add(&v, "--cut-tear");
        }
    }
    if (b->o.flash_trace) {
        hdc_boot_argv_add(&v, "--flash-trace");
    }
    hdc_boot_argv_add(&v, "--");
    for (i = 0; i < b->o.image_argc; ++i) {
        hdc_boot_argv_add(&v, b->o.image_argv[i]);
    }
    if (v.overflow) {
        (void)fprintf(stderr, "hdc-boot: reset: too many arguments\n");
        return;
    }
    (void)fprintf(stderr, "hdc-boot: ECU reset\n");
    (void)fflush(NULL);
    (void)execv(b->self_exe, v.argv);
    (void)fprintf(stderr, "hdc-boot: reset: cannot exec %s: %s\n", b->self_exe, strerror(errno));
}

/* At most one COPY_CHUNK of what is left. */
static uint32_t chunk_of(uint32_t left)
{
    uint32_t n = left;
    if (n > (uint32_t)COPY_CHUNK) {
        n = (uint32_t)COPY_CHUNK;
    }
    return n;
}

/* The slot's payload into a sealed memfd; returns it, or -1. */
static int payload_memfd(const boot_state *b, const hdc_boot_slot_info *s, hdc_boot_slot slot)
{
    uint8_t chunk[COPY_CHUNK];
    uint8_t digest[HDC_BOOT_SHA256_BYTES];
    hdc_boot_sha256_ctx h;
    uint32_t offset = 0U;
    uint32_t done;
    const uint32_t len = s->header.payload_length;
    const int fd = memfd_create((slot == HDC_BOOT_SLOT_A) ? "hdc-slot-A" : "hdc-slot-B",
                                MFD_CLOEXEC | MFD_ALLOW_SEALING);
    if (fd < 0) {
        (void)fprintf(stderr, "hdc-boot: memfd_create: %s\n", strerror(errno));
        return -1;
    }
    if (!hdc_boot_map_offset(hdc_boot_map_load_address(slot), &offset)) {
        (void)close(fd);
        return -1;
    }
    done = 0U;
    while (done < len) {
        const uint32_t n = chunk_of(len - done);
        /* the medium itself, not the cut wrapper: reads are no ops anyway */
        if ((b->file.fd < 0)
            || (b->cut.inner.ops->read(b->cut.inner.ctx, offset + done, chunk, n) != (int)HDC_FLASH_OK)
            || (write(fd, chunk, (size_t)n) != (ssize_t)n)) {
            (void)fprintf(stderr, "hdc-boot: copying slot %s: %s\n", slot_name(slot), strerror(errno));
            (void)close(fd);
            return -1;
        }
        done += n;
    }
    if (fcntl(fd, F_ADD_SEALS, F_SEAL_SHRINK | F_SEAL_GROW | F_SEAL_WRITE | F_SEAL_SEAL) != 0) {
        (void)fprintf(stderr, "hdc-boot: sealing the image: %s\n", strerror(errno));
        (void)close(fd);
        return -1;
    }
    /* hash what will run, from the sealed copy: it must be what the signature covers */
    hdc_boot_sha256_init(&h);
    done = 0U;
    while (done < len) {
        const uint32_t n = chunk_of(len - done);
        if (pread(fd, chunk, (size_t)n, (off_t)done) != (ssize_t)n) {
            (void)close(fd);
            return -1;
        }
        hdc_boot_sha256_update(&h, chunk, n);
        done += n;
    }
    hdc_boot_sha256_final(&h, digest);
    if (!hdc_boot_digest_equal(digest, s->header.payload_sha256, (uint32_t)HDC_BOOT_SHA256_BYTES)) {
        (void)fprintf(stderr, "hdc-boot: slot %s changed after it was verified: not started\n",
                slot_name(slot));
        (void)close(fd);
        return -1;
    }
    return fd;
}

/* Start the image of the decision; returns only if it could not be started. */
static void jump(boot_state *b)
{
    static const char *const SLOT_ARG[2] = {"A", "B"};
    const hdc_boot_slot slot = b->decision.boot;
    const hdc_boot_slot_info *s = &b->slots[(slot == HDC_BOOT_SLOT_B) ? 1 : 0];
    hdc_boot_state_record rec;
    hdc_boot_argv v;
    int i;
    int fd;
    const int32_t left = hdc_boot_cut_left(&b->cut);
    fd = payload_memfd(b, s, slot);
    if (fd < 0) {
        return;
    }
    hdc_boot_state_from_decision(&b->decision, b->slots, slot, false, &rec);
    hdc_boot_argv_init(&v);
    hdc_boot_argv_add(&v, "hdc-drive");
    for (i = 0; i < b->o.image_argc; ++i) {
        hdc_boot_argv_add(&v, b->o.image_argv[i]);
    }
    hdc_boot_argv_add(&v, "--interface");
    hdc_boot_argv_add(&v, b->o.ifname);
    hdc_boot_argv_add(&v, "--boot-slot");
    hdc_boot_argv_add(&v, SLOT_ARG[(slot == HDC_BOOT_SLOT_B) ? 1 : 0]);
    hdc_boot_argv_add(&v, "--boot-flash");
    hdc_boot_argv_add(&v, b->o.flash_path);
    hdc_boot_argv_add(&v, "--boot-exe");
    hdc_boot_argv_add(&v, b->self_exe);
    hdc_boot_state_hex(&rec, v.state_hex);
    hdc_boot_argv_add(&v, "--boot-state");
    hdc_boot_argv_add(&v, v.state_hex);
    hdc_boot_argv_add(&v, "--boot-version");
    hdc_boot_argv_add(&v, "hdc-boot native " HDC_BOOT_NATIVE_VERSION);
    if (left >= 0) {
        (void)snprintf(v.number, sizeof(v.number), "%ld", (long)left);
        hdc_boot_argv_add(&v, "--boot-cut-after-ops");
        hdc_boot_argv_add(&v, v.number);
        if (b->o.cut_tear) {
            hdc_boot_argv_add(&v, "--boot-cut-tear");
        }
    }
    if (b->o.flash_trace) {
        hdc_boot_argv_add(&v, "--boot-flash-trace");
    }
    if (v.overflow) {
        (void)fprintf(stderr, "hdc-boot: too many image arguments\n");
        (void)close(fd);
        return;
    }
    (void)fprintf(stderr, "hdc-boot: booting slot %s (%s), version %.32s\n", slot_name(slot),
            rule_name(b->decision.rule), (const char *)s->header.version);
    (void)fflush(NULL);
    hdc_flash_file_close(&b->file); /* O_CLOEXEC anyway; the image opens the file itself */
    (void)fexecve(fd, v.argv, environ);
    (void)fprintf(stderr, "hdc-boot: slot %s does not run here (%s): staying in the bootloader\n",
            slot_name(slot), strerror(errno));
    (void)close(fd);
    /* reopen: the bootloader serves UDS on */
    if (hdc_flash_file_open(&b->file, &b->flash, b->o.flash_path, FLASH_PAGE_BYTES, FLASH_PAGES)
        == (int)HDC_FLASH_OK) {
        hdc_boot_cut_wrap(&b->cut, &b->flash, &b->file, left, b->o.cut_tear, b->o.flash_trace);
    }
}

/* ------------------------------------------------------------------ the UDS loop */

static int bus_pass(boot_state *b, int wait_ms)
{
    struct pollfd p;
    hdc_isotp_frame tx;
    int r;
    p.fd = b->bus;
    p.events = POLLIN;
    p.revents = 0;
    r = poll(&p, 1, wait_ms);
    if ((r < 0) && (errno != EINTR)) {
        perror("hdc-boot: poll");
        return -1;
    }
    while (r > 0) {
        hdc_can_frame f;
        struct pollfd again;
        const int got = hdc_socketcan_read(b->bus, &f);
        if (got < 0) {
            perror("hdc-boot: read");
            return -1;
        }
        if (got == 1) {
            hdc_isotp_frame in;
            in.id = f.id;
            in.dlc = f.dlc;
            (void)memcpy(in.data, f.data, sizeof(in.data));
            (void)hdc_boot_uds_receive(&b->uds, &in, now_ms());
        }
        again.fd = b->bus;
        again.events = POLLIN;
        again.revents = 0;
        r = poll(&again, 1, 0); /* drain what is there, then serve */
    }
    hdc_boot_uds_poll(&b->uds, now_ms());
    while (hdc_boot_uds_pop_frame(&b->uds, now_ms(), &tx)) {
        hdc_can_frame f;
        f.id = tx.id;
        f.dlc = tx.dlc;
        (void)memcpy(f.data, tx.data, sizeof(f.data));
        if ((hdc_socketcan_write(b->bus, &f) != 0) && (errno != ENOBUFS) && (errno != EAGAIN)) {
            perror("hdc-boot: write");
            return -1;
        }
    }
    return 0;
}

static int serve(boot_state *b)
{
    const uint32_t listen_end = now_ms() + (uint32_t)b->o.listen_ms;
    bool stay = b->o.programming || (b->decision.boot == HDC_BOOT_SLOT_NONE);
    if (b->decision.boot == HDC_BOOT_SLOT_NONE) {
        (void)fprintf(stderr, "hdc-boot: no image to boot: serving UDS on %s\n", b->o.ifname);
    } else if (b->o.programming) {
        (void)fprintf(stderr, "hdc-boot: programming session on request: serving UDS on %s\n",
                b->o.ifname);
    } else {
        /* the listen window: nothing to report */
    }
    for (;;) {
        const bool busy = !hdc_uds_server_idle(&b->uds.server);
        if (bus_pass(b, busy ? 1 : 5) != 0) {
            return 1;
        }
        if (b->reset_requested || b->timeout_reset) {
            reset_into_boot(b);
            return 1; /* exec failed */
        }
        if (!stay && (hdc_boot_uds_session(&b->uds) == (uint8_t)HDC_UDS_SESSION_PROGRAMMING)) {
            stay = true;
            (void)fprintf(stderr, "hdc-boot: programming session requested in the listen window\n");
        }
        /* not in the middle of an answer: idle as of after this pass; the window is over
         * once now - end is "not negative" in wrapping ms (below half the counter's range) */
        const uint32_t since_end = now_ms() - listen_end;
        if (!stay && (since_end < 0x80000000U) && hdc_uds_server_idle(&b->uds.server)) {
            jump(b);
            stay = true; /* it did not start: the bootloader stays */
        }
    }
}

int main(int argc, char **argv)
{
    static boot_state b;
    hdc_boot_uds_config ucfg;
    ssize_t n;
    int rc;
    int fr;

    rc = boot_parse(argc, argv, &b.o);
    if (rc > 0) {
        boot_print_help();
        return 0;
    }
    if (rc < 0) {
        (void)fputs("usage: hdc-boot --flash FILE [--interface IF] [-- IMAGE ARGS...] (--help)\n", stderr);
        return 2;
    }
    n = readlink("/proc/self/exe", b.self_exe, sizeof(b.self_exe) - 1U);
    if (n <= 0) {
        (void)fprintf(stderr, "hdc-boot: cannot find its own executable: %s\n", strerror(errno));
        return 2;
    }
    b.self_exe[n] = '\0';
    if (hdc_flash_file_open(&b.file, &b.flash, b.o.flash_path, FLASH_PAGE_BYTES, FLASH_PAGES)
        != (int)HDC_FLASH_OK) {
        (void)fprintf(stderr, "hdc-boot: cannot use %s as the flash (a %d-byte file of %d pages)\n",
                b.o.flash_path, FLASH_PAGE_BYTES * FLASH_PAGES, FLASH_PAGES);
        return 2;
    }
    if (!hdc_boot_map_fits(&b.flash)) {
        (void)fprintf(stderr, "hdc-boot: the flash geometry does not fit the map\n");
        return 2;
    }
    hdc_boot_cut_wrap(&b.cut, &b.flash, &b.file, b.o.cut_after_ops, b.o.cut_tear, b.o.flash_trace);
    b.cfg.hardware_id = (uint32_t)HDC_BOOT_HW_LINUX_X86_64;
    b.cfg.keys = hdc_boot_built_in_keys();
    b.cfg.kick = NULL;
    b.cfg.kick_ctx = NULL;

    if (b.o.decide_only) {
        hdc_boot_classify(&b.flash, &b.cfg, HDC_BOOT_SLOT_A, &b.slots[0]);
        hdc_boot_classify(&b.flash, &b.cfg, HDC_BOOT_SLOT_B, &b.slots[1]);
        b.decision = hdc_boot_decide(b.slots);
        print_decision_json(&b.decision, b.slots);
        hdc_flash_file_close(&b.file);
        return 0;
    }
    fr = hdc_boot_power_on(&b.flash, &b.cfg, b.slots, &b.decision);
    if (fr != (int)HDC_FLASH_OK) {
        (void)fprintf(stderr, "hdc-boot: writing the tried mark failed (%d): decided again\n", fr);
    }
    b.bus = hdc_socketcan_open(b.o.ifname);
    if (b.bus < 0) {
        return 2;
    }
    if (!hdc_boot_update_init(&b.update, &b.flash, &b.cfg, &b.decision, b.slots)) {
        (void)fprintf(stderr, "hdc-boot: the download state machine refused the flash map\n");
        return 2;
    }
    (void)memset(&ucfg, 0, sizeof(ucfg));
    ucfg.port.random = boot_port_random;
    ucfg.port.reset = boot_port_reset;
    ucfg.port.session_timeout = boot_port_session_timeout;
    ucfg.port.ctx = &b;
    ucfg.update = &b.update;
    ucfg.boot_cfg = &b.cfg;
    ucfg.decision = b.decision;
    ucfg.slots[0] = b.slots[0];
    ucfg.slots[1] = b.slots[1];
    ucfg.programming = b.o.programming;
    (void)snprintf((char *)ucfg.boot_version, sizeof(ucfg.boot_version), "%s",
            "hdc-boot native " HDC_BOOT_NATIVE_VERSION);
    hdc_boot_native_uid(ucfg.serial);
    if (!hdc_boot_uds_init(&b.uds, &ucfg, now_ms())) {
        (void)fprintf(stderr, "hdc-boot: the UDS server refused its configuration\n");
        return 2;
    }
    return serve(&b);
}
