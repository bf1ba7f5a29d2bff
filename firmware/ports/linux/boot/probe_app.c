/* boot-probe: a small image for the process-level power-cut tests (tests/boot). It is what
 * hdc-drive is to the bootloader, minus the drive: started by hdc-boot from a slot, it answers
 * UDS with the application profile (F189 from its header, FD00, ECUReset and DSC 02 into
 * hdc-boot), counts one "cycle" per millisecond and confirms itself after PROBE_CONFIRM_TICKS
 * of them, so an update of it is a few TransferData blocks instead of the drive's ~45 and the
 * full matrix of cuts stays quick.
 *
 * Built with -DHDC_BOOT_NEVER_CONFIRM=1 it never confirms; with -DHDC_PROBE_EXIT_AT_START=1 it
 * exits at once (an image that does not start), both for the rollback tests. Options it does
 * not know (the drive's, which hdc-boot passes to every image) are ignored. */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <poll.h>
#include <stdio.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "boot_args.h"
#include "drive_uds.h"
#include "socketcan.h"

#ifndef HDC_PROBE_EXIT_AT_START
#define HDC_PROBE_EXIT_AT_START 0
#endif

enum {
    PROBE_CONFIRM_TICKS = 20,
    PROBE_TICK_NS = 1000000
};

static long long probe_now_ns(void)
{
    struct timespec ts;
    (void)clock_gettime(CLOCK_MONOTONIC, &ts);
    return ((long long)ts.tv_sec * 1000000000LL) + ts.tv_nsec;
}

int main(int argc, char **argv)
{
    static hdc_drive_uds uds;
    hdc_boot_args args;
    const char *ifname = "vcan0";
    long long next_tick;
    int fd;
    int i;
    if (HDC_PROBE_EXIT_AT_START != 0) {
        (void)fputs("boot-probe: this test image exits at start\n", stderr);
        return 3;
    }
    hdc_boot_args_init(&args);
    for (i = 1; i < argc; ++i) {
        const int taken = hdc_boot_args_take(&args, argc, argv, i);
        if (taken < 0) {
            return 2;
        }
        if (taken > 0) {
            if (taken == 2) {
                ++i; /* the option's value */
            }
        } else if ((strcmp(argv[i], "--interface") == 0) && ((i + 1) < argc)) {
            ifname = argv[i + 1];
            ++i;
        } else {
            /* an option of another image: not ours */
        }
    }
    if (!hdc_boot_args_valid(&args) || !args.booted) {
        (void)fputs("boot-probe: a test image that runs only from hdc-boot's slots\n", stderr);
        return 2;
    }
    fd = hdc_socketcan_open(ifname);
    if (fd < 0) {
        return 2;
    }
    if (hdc_drive_uds_open(&uds, &args, (uint32_t)PROBE_CONFIRM_TICKS, PROBE_TICK_NS, NULL,
                           probe_now_ns()) != 0) {
        return 2;
    }
    next_tick = probe_now_ns() + PROBE_TICK_NS;
    while (!hdc_drive_uds_reset_due(&uds)) {
        struct pollfd p;
        long long wait = next_tick - probe_now_ns();
        int r;
        p.fd = fd;
        p.events = POLLIN;
        p.revents = 0;
        r = poll(&p, 1, (wait > 0) ? (int)((wait / 1000000LL) + 1LL) : 0);
        if ((r < 0) && (errno != EINTR)) {
            perror("boot-probe: poll");
            return 1;
        }
        if (r > 0) {
            hdc_can_frame f;
            const int got = hdc_socketcan_read(fd, &f);
            if (got < 0) {
                perror("boot-probe: read");
                return 1;
            }
            if (got == 1) {
                (void)hdc_drive_uds_frame(&uds, &f, probe_now_ns());
            }
        }
        if ((probe_now_ns() - next_tick) >= 0) {
            next_tick += PROBE_TICK_NS;
            if ((probe_now_ns() - next_tick) > (10LL * PROBE_TICK_NS)) {
                next_tick = probe_now_ns() + PROBE_TICK_NS; /* late: carry on from now */
            }
            if (hdc_drive_uds_after_cycle(&uds, fd, probe_now_ns()) != 0) {
                return 1;
            }
        }
    }
    (void)hdc_drive_uds_reset(&uds, ifname, argc, argv);
    return 1;
}
