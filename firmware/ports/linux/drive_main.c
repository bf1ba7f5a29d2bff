/* hdc-drive: the drive firmware as a Linux process on a SocketCAN interface.
 *
 *   hdc-drive --interface vcan0 [--store FILE] [--mode follow|master] ...   (--help: HELP)
 *
 * --store FILE: the parameter store (firmware/store) in a file with the STM32G474's geometry
 *   (two 2 KiB pages); the drive boots from it and PARAM_REQUEST SAVE (the console's `save`)
 *   writes it: the documented way to configure the drive (parameter writes, then SAVE).
 * --config FILE: the bench's form, a raw hdc_config image of this very build behind a checked
 *   header (config_file.h), no store: SAVE refused.
 *
 * follow (default): lockstep with a cycle master; SYNC(k) closes cycle k and is answered with
 *   TORQUE_CMD(k). If the drive takes no SYNC for --sync-watchdog-ms (a refused one does not
 *   count), it counts a missed SYNC period; sync_timeout_cycles of them fault it to zero
 *   torque. --sync-watchdog-ms 0: no watchdog, for a master that runs simulated time (the
 *   lockstep bench): a slow bench is a paused world, not a dead one; gaps in SYNC's cycle
 *   numbers are still bridged or fault.
 * master: the drive keeps the time with absolute deadlines (clock_nanosleep, CLOCK_MONOTONIC):
 *   at t_k it sends SYNC(k), the plant answers with its measurements, and the cycle closes as
 *   soon as they are in or at t_k + --deadline-us (a deadline miss: the last torque is
 *   repeated, as for a lost frame). Timing statistics go to --stats FILE (JSON) at exit.
 * SIGINT/SIGTERM: the drive is disabled, a zero TORQUE_CMD is sent, the process exits 0.
 *
 * Started by hdc-boot (the --boot-* options, boot_args.h) the drive also answers UDS
 * (drive_uds.h: DIDs, DSC 02 and ECUReset refused while ARMED/RUNNING, one frame per joint
 * cycle), confirms its image after HDC_BOOT_CONFIRM_CYCLES taken SYNCs, and resets by an exec
 * of hdc-boot. Without them nothing of that runs. */
#define _GNU_SOURCE /* ppoll */
#include <errno.h>
#include <poll.h>
#include <signal.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "boot_args.h"
#include "boot_image.h"
#include "config_file.h"
#include "flash_file.h"
#include "drive.h"
#include "drive_uds.h"
#include "socketcan.h"

#define LATENCY_BIN_US 10U
#define LATENCY_BINS 10000U /* up to 100 ms */

static volatile sig_atomic_t stop_requested = 0; /* the only global: signal handlers need it */

static void on_signal(int sig)
{
    (void)sig;
    stop_requested = 1;
}

typedef struct {
    const char *ifname;
    const char *config_path;
    const char *store_path;
    const char *stats_path;
    bool master;
    long sync_watchdog_ms;
    long deadline_us;
    long cycles;
    long meas_hold_max; /* -1: the drive's default */
    hdc_boot_args boot; /* from hdc-boot; boot.booted false when started on its own */
} options;

typedef struct {
    unsigned long cycles;
    unsigned long deadline_misses; /* cycle closed at the deadline without all measurements */
    unsigned long late_wakeups;    /* the timer woke more than half a period late */
    unsigned long max_wake_late_us;
    unsigned long latency_max_us;
    unsigned long latency_count;
    unsigned long tick_max_ns;
    unsigned int latency_hist[LATENCY_BINS];
} timing_stats;

static long long now_ns(void)
{
    struct timespec ts;
    (void)clock_gettime(CLOCK_MONOTONIC, &ts);
    return ((long long)ts.tv_sec * 1000000000LL) + ts.tv_nsec;
}

/* The loops end on a stop request, or once an ECU reset / DSC 02 was answered over UDS. */
static bool leaving(const hdc_drive_uds *uds)
{
    return (stop_requested != 0) || hdc_drive_uds_reset_due(uds);
}

static void sleep_until(long long t_ns)
{
    struct timespec ts;
    const long long sec = t_ns / 1000000000LL;
    ts.tv_sec = (time_t)sec;
    ts.tv_nsec = (long)(t_ns % 1000000000LL);
    while ((clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL) == EINTR)
           && !stop_requested) {
    }
}

static int flush_drive_tx(int fd, hdc_drive *drive)
{
    hdc_can_frame f;
    while (hdc_drive_pop_tx(drive, &f)) {
        if (hdc_socketcan_write(fd, &f) != 0) {
            /* a full TX queue on the interface: the frame is lost, the peer's E2E sees it */
            if ((errno != ENOBUFS) && (errno != EAGAIN)) {
                perror("hdc-drive: write");
                return -1;
            }
        }
    }
    return 0;
}

/* Read and handle frames until t_end_ns, or until the open cycle has all its measurements
 * (until_complete), or until the drive took a SYNC (until_sync: returns 1; it answered with a
 * TORQUE_CMD). A SYNC it refused (corrupt, stale, not the next period) is no cycle: the SYNC
 * watchdog runs on, so a master whose count the drive cannot follow is declared lost (and a
 * new count starts) instead of being refused forever. 0: time is up or the wait condition
 * holds; -1 on error. */
static int service(int fd, hdc_drive *drive, hdc_drive_uds *uds, long long t_end_ns,
                   int until_complete, int until_sync, timing_stats *st)
{
    for (;;) {
        hdc_can_frame f;
        struct pollfd p;
        struct timespec wait;
        long long left = t_end_ns - now_ns();
        long long left_s;
        const long long uds_wait = hdc_drive_uds_wait_ns(uds);
        int r;
        if (leaving(uds) || (left <= 0) || (until_complete && hdc_drive_cycle_complete(drive))) {
            return 0;
        }
        if ((uds_wait >= 0) && (uds_wait < left)) {
            left = uds_wait; /* a UDS answer is being sent: wake for its next slot */
        }
        p.fd = fd;
        p.events = POLLIN;
        p.revents = 0;
        /* ppoll: a nanosecond timeout, so waiting never overshoots the cycle's deadline */
        left_s = left / 1000000000LL;
        wait.tv_sec = (time_t)left_s;
        wait.tv_nsec = (long)(left % 1000000000LL);
        r = ppoll(&p, 1, &wait, NULL);
        if (r < 0) {
            if (errno == EINTR) {
                continue;
            }
            perror("hdc-drive: poll");
            return -1;
        }
        if (r == 0) {
            if (hdc_drive_uds_between(uds, fd, now_ns()) != 0) {
                return -1;
            }
            continue;
        }
        r = hdc_socketcan_read(fd, &f);
        if (r < 0) {
            perror("hdc-drive: read");
            return -1;
        }
        if ((r == 1) && hdc_drive_uds_frame(uds, &f, now_ns())) {
            r = 0; /* a diagnostic request: the UDS server's, not the drive's */
        }
        if (r == 1) {
            const long long t0 = now_ns();
            const uint32_t cycles = drive->cycles; /* moves once per joint cycle run */
            hdc_drive_receive(drive, &f);
            if (f.id == 0x080U) {
                const long long dt = now_ns() - t0;
                hdc_drive_report_tick_time(drive, (uint32_t)dt);
                if ((unsigned long)dt > st->tick_max_ns) {
                    st->tick_max_ns = (unsigned long)dt;
                }
            }
            if (flush_drive_tx(fd, drive) != 0) {
                return -1;
            }
            /* a taken SYNC: its TORQUE_CMD has left, now the cycle's one UDS frame */
            if ((f.id == 0x080U) && (drive->cycles != cycles)
                && (hdc_drive_uds_after_cycle(uds, fd, now_ns()) != 0)) {
                return -1;
            }
            if (until_sync && (f.id == 0x080U) && (drive->cycles != cycles)) {
                return 1;
            }
        }
        if (hdc_drive_uds_between(uds, fd, now_ns()) != 0) {
            return -1;
        }
    }
}

static void record_latency(timing_stats *st, long long ns)
{
    const long long ns_us = ns / 1000LL;
    const unsigned long us = (ns > 0) ? (unsigned long)ns_us : 0UL;
    const unsigned long bin = us / LATENCY_BIN_US;
    st->latency_hist[(bin < LATENCY_BINS) ? bin : (LATENCY_BINS - 1U)]++;
    st->latency_count++;
    if (us > st->latency_max_us) {
        st->latency_max_us = us;
    }
}

static unsigned long percentile_us(const timing_stats *st, double q)
{
    unsigned long seen = 0UL;
    const unsigned long want = (unsigned long)(q * (double)st->latency_count);
    unsigned i;
    for (i = 0U; i < LATENCY_BINS; ++i) {
        seen += st->latency_hist[i];
        if (seen > want) {
            return ((unsigned long)i + 1UL) * LATENCY_BIN_US;
        }
    }
    return st->latency_max_us;
}

static void write_stats(const options *o, const timing_stats *st, const hdc_drive *drive)
{
    FILE *f;
    if (o->stats_path == NULL) {
        return;
    }
    f = fopen(o->stats_path, "w");
    if (f == NULL) {
        perror("hdc-drive: stats file");
        return;
    }
    (void)fprintf(f, "{\n  \"mode\": \"%s\",\n  \"cycles\": %lu,\n  \"deadline_misses\": %lu,\n"
               "  \"late_wakeups\": %lu,\n  \"max_wake_late_us\": %lu,\n"
               "  \"sync_to_torque_us\": {\"p50\": %lu, \"p99\": %lu, \"max\": %lu, \"bin_us\": %u},\n"
               "  \"tick_max_ns\": %lu,\n  \"e2e_errors\": %lu,\n  \"final_state\": %d,\n"
               "  \"fault_bits\": %u\n}\n",
            o->master ? "master" : "follow", st->cycles, st->deadline_misses, st->late_wakeups,
            st->max_wake_late_us, percentile_us(st, 0.50), percentile_us(st, 0.99),
            st->latency_max_us, LATENCY_BIN_US, st->tick_max_ns,
            (unsigned long)drive->e2e_errors, (int)drive->state, (unsigned)drive->fault_bits);
    (void)fclose(f);
}

static int run_follow(int fd, hdc_drive *drive, hdc_drive_uds *uds, const options *o,
                      timing_stats *st)
{
    const bool watched = (o->sync_watchdog_ms > 0);
    /* unwatched: wake once a second all the same, to see a stop request */
    const long long watchdog = watched ? (o->sync_watchdog_ms * 1000000LL) : 1000000000LL;
    long long last = now_ns();
    while (!leaving(uds)) {
        const int r = service(fd, drive, uds, last + watchdog, 0, 1, st);
        if (r < 0) {
            return -1;
        }
        if (r == 1) {
            st->cycles++;
            last = now_ns();
            if ((o->cycles > 0) && ((long)st->cycles >= o->cycles)) {
                break;
            }
        } else if (!leaving(uds) && !watched) {
            last = now_ns(); /* simulated time: waiting for the master is not a fault */
        } else if (!leaving(uds)) {
            hdc_drive_sync_timeout(drive); /* a watchdog period without SYNC */
            if (flush_drive_tx(fd, drive) != 0) {
                return -1;
            }
            last = now_ns();
        } else {
            /* a stop request or a reset: the loop ends */
        }
    }
    return 0;
}

static int run_master(int fd, hdc_drive *drive, hdc_drive_uds *uds, const options *o,
                      timing_stats *st)
{
    const float period_ns = hdc_config_joint_period(&drive->cfg) * 1e9f;
    const long long period = (long long)period_ns;
    long long t_k = now_ns() + period;
    while (!leaving(uds) && ((o->cycles <= 0) || ((long)st->cycles < o->cycles))) {
        long long late;
        long long t_sync;
        sleep_until(t_k);
        late = now_ns() - t_k;
        if (late > ((long long)st->max_wake_late_us * 1000LL)) {
            const long long late_us = late / 1000LL;
            st->max_wake_late_us = (unsigned long)late_us;
        }
        if (late > (period / 2)) {
            st->late_wakeups++;
        }
        hdc_drive_open_cycle(drive);
        t_sync = now_ns();
        if (flush_drive_tx(fd, drive) != 0) {
            return -1;
        }
        if (service(fd, drive, uds, t_k + (o->deadline_us * 1000LL), 1, 0, st) < 0) {
            return -1;
        }
        if (!hdc_drive_cycle_complete(drive)) {
            st->deadline_misses++;
        }
        hdc_drive_close_cycle(drive);
        if ((flush_drive_tx(fd, drive) != 0) || (hdc_drive_uds_after_cycle(uds, fd, now_ns()) != 0)) {
            return -1;
        }
        record_latency(st, now_ns() - t_sync);
        st->cycles++;
        /* frames between cycles (commands, set-points), then the next absolute deadline;
         * a cycle that overran does not shift the grid: its slot is simply lost */
        if (service(fd, drive, uds, (t_k + period) - (period / 20), 0, 0, st) < 0) {
            return -1;
        }
        t_k += period;
        /* a cycle that overran by more than half a period gives up its slots; the grid of
         * absolute deadlines never shifts */
        while ((now_ns() - t_k) > (period / 2)) {
            t_k += period;
            st->late_wakeups++;
        }
    }
    return 0;
}

/* A whole decimal number: strtol's errno (range) and end pointer (trailing text) checked. */
static bool parse_long(const char *text, long *value)
{
    char *end = NULL;
    errno = 0;
    *value = strtol(text, &end, 10);
    return (errno == 0) && (end != text) && (*end == '\0');
}

static int bad_number(const char *option, const char *text)
{
    (void)fprintf(stderr, "hdc-drive: %s needs a whole number, not '%s'\n", option, text);
    return -1;
}

static int parse(int argc, char **argv, options *o)
{
    int i;
    o->ifname = "vcan0";
    o->config_path = NULL;
    o->store_path = NULL;
    o->stats_path = NULL;
    o->master = false;
    o->sync_watchdog_ms = 20;
    o->deadline_us = 800;
    o->cycles = 0;
    o->meas_hold_max = -1;
    hdc_boot_args_init(&o->boot);
    for (i = 1; i < argc; ++i) {
        const char *a = argv[i];
        const char *v = ((i + 1) < argc) ? argv[i + 1] : NULL;
        const int taken = hdc_boot_args_take(&o->boot, argc, argv, i);
        if (taken < 0) {
            return -1;
        }
        if (taken > 0) { /* one of hdc-boot's --boot-* options */
            if (taken == 2) {
                ++i;
            }
            continue;
        }
        if ((strcmp(a, "--help") == 0) || (strcmp(a, "-h") == 0)) {
            return 1;
        }
        if (v == NULL) {
            (void)fprintf(stderr, "hdc-drive: %s needs a value\n", a);
            return -1;
        }
        if (strcmp(a, "--interface") == 0) {
            o->ifname = v;
        } else if (strcmp(a, "--config") == 0) {
            o->config_path = v;
        } else if (strcmp(a, "--store") == 0) {
            o->store_path = v;
        } else if (strcmp(a, "--stats") == 0) {
            o->stats_path = v;
        } else if (strcmp(a, "--mode") == 0) {
            if ((strcmp(v, "master") != 0) && (strcmp(v, "follow") != 0)) {
                (void)fprintf(stderr, "hdc-drive: --mode is 'follow' or 'master', not '%s'\n", v);
                return -1;
            }
            o->master = (strcmp(v, "master") == 0);
        } else if (strcmp(a, "--sync-watchdog-ms") == 0) {
            if (!parse_long(v, &o->sync_watchdog_ms)) {
                return bad_number(a, v);
            }
        } else if (strcmp(a, "--deadline-us") == 0) {
            if (!parse_long(v, &o->deadline_us)) {
                return bad_number(a, v);
            }
        } else if (strcmp(a, "--cycles") == 0) {
            if (!parse_long(v, &o->cycles)) {
                return bad_number(a, v);
            }
        } else if (strcmp(a, "--meas-hold-max") == 0) {
            const hdc_param_info *range = hdc_param_find((uint16_t)HDC_PARAM_MEAS_HOLD_MAX);
            if (!parse_long(v, &o->meas_hold_max)) {
                return bad_number(a, v);
            }
            if ((range == NULL) || ((double)o->meas_hold_max < (double)range->min)
                || ((double)o->meas_hold_max > (double)range->max)) { /* the table's range */
                (void)fprintf(stderr, "hdc-drive: --meas-hold-max must be in [%.0f, %.0f] cycles\n",
                        (range != NULL) ? (double)range->min : 0.0,
                        (range != NULL) ? (double)range->max : 0.0);
                return -1;
            }
        } else {
            (void)fprintf(stderr, "hdc-drive: unknown option %s (try --help)\n", a);
            return -1;
        }
        ++i;
    }
    if (!hdc_boot_args_valid(&o->boot)) {
        return -1;
    }
    if ((o->sync_watchdog_ms < 0) || (o->deadline_us < 10)) {
        (void)fprintf(stderr, "hdc-drive: --sync-watchdog-ms must be >= 0 (0: none), --deadline-us >= 10\n");
        return -1;
    }
    return 0;
}

/* --help: every option, what it does, its default (protocol/README.md has the bus), in parts
 * below C99's 4095-character string limit. */
static void print_help(void)
{
    static const char *const HELP[] = {
        "usage: hdc-drive [--interface IF] [--store FILE] [--mode follow|master]\n"
        "                 [--sync-watchdog-ms MS] [--deadline-us US] [--cycles N] [--stats FILE]\n"
        "                 [--meas-hold-max N] [--config FILE] [--help]\n"
        "\n"
        "The drive firmware as a Linux process on one SocketCAN interface. Its bus is\n"
        "protocol/hdc.dbc, documented in protocol/README.md (frames, parameters, fault bits, and\n"
        "\"Talking to the drive\"). Only classic data frames with 11-bit IDs are read: extended\n"
        "(29-bit), RTR, error and CAN FD frames are dropped unseen, and so are 11-bit IDs the\n"
        "DBC does not define.\n"
        "\n"
        "  --interface IF         SocketCAN interface to bind (default vcan0).\n"
        "  --store FILE           the parameter store: a file with the STM32G474 store's geometry\n"
        "                         (two 2 KiB pages), created erased if missing. The drive boots\n"
        "                         from its newest valid parameter set (an erased store: the\n"
        "                         defaults), and PARAM_REQUEST SAVE writes the running set into it.\n"
        "                         This is how to configure the drive: PARAM_REQUEST WRITE of the\n"
        "                         parameters (ids in protocol/README.md, \"Parameters\"; or\n"
        "                         `hdcon set`), then SAVE. Without --store: the paper's defaults,\n"
        "                         and SAVE is answered STORAGE_ERROR.\n",
        "  --mode follow|master   follow (default): a cycle master sends SYNC(k), which closes\n"
        "                         joint cycle k; the drive answers each SYNC it takes with\n"
        "                         TORQUE_CMD(k). master: the drive sends SYNC itself every joint\n"
        "                         period (ts / joint_ratio, absolute deadlines) and closes each\n"
        "                         cycle when both joint measurements are in or at --deadline-us.\n"
        "  --sync-watchdog-ms MS  follow mode: the wall-clock SYNC watchdog, ms (default 20;\n"
        "                         0: none). Only a SYNC the drive takes (answers with a TORQUE_CMD)\n"
        "                         restarts it; a corrupted, repeated, stale or out-of-range SYNC\n"
        "                         does not. Each expiry counts as one joint period without SYNC,\n"
        "                         so sync_timeout_cycles (parameter 93, default 5) expiries in a\n"
        "                         row fault an ARMED or RUNNING drive SYNC_LOST with a zero\n"
        "                         TORQUE_CMD: the time-out is sync_timeout_cycles x MS (100 ms by\n"
        "                         default), not sync_timeout_cycles joint periods unless MS is the\n"
        "                         joint period. Every 100 expiries the drive sends DRIVE_STATUS\n"
        "                         (the idle heartbeat). 0 is for a master in simulated time (the\n"
        "                         lockstep bench): no wall-clock time-out and no idle heartbeat;\n"
        "                         gaps in SYNC's cycle numbers are still bridged (meas_hold_max)\n"
        "                         or fault SYNC_LOST.\n",
        "  --deadline-us US       master mode: a cycle's deadline after its SYNC, us (default 800,\n"
        "                         at least 10); a cycle closed at it without both joint\n"
        "                         measurements is a deadline miss (the last torque is repeated).\n"
        "  --cycles N             stop after N cycles (default 0: until SIGINT or SIGTERM); in\n"
        "                         follow mode a cycle is a SYNC the drive took.\n"
        "  --stats FILE           at exit, timing statistics as JSON: cycles, deadline misses, late\n"
        "                         wake-ups, SYNC-to-TORQUE_CMD latency (master mode), the longest\n"
        "                         joint tick, E2E errors, the final state and fault bits.\n"
        "  --meas-hold-max N      set parameter meas_hold_max (90: joint cycles a missing joint\n"
        "                         measurement is bridged before MEAS_LOST) at start, over the\n"
        "                         stored or default value; 0..10.\n"
        "  --config FILE          for the bench only: a raw hdc_config image of this very build\n"
        "                         (header: magic HDCCFG, format version 1, image size, CRC-32),\n"
        "                         written by hil.bench.firmware_config.write_config_file. Its\n"
        "                         layout is this build's compiler's: anything else configures the\n"
        "                         drive with --store and parameter writes. No store: SAVE is\n"
        "                         refused. Excludes --store.\n"
        "  -h, --help             this text.\n"
        "\n"
        "Started by hdc-boot (the bootloader, from a slot of its flash file) the drive gets its\n"
        "--boot-* options too (firmware/ports/linux/boot_args.h): it then also answers UDS on\n"
        "0x7E0/0x7E8 (DIDs; DSC 02 and ECU reset refused while ARMED or RUNNING), confirms its\n"
        "image after 1000 taken SYNCs, and an ECU reset or DSC 02 restarts hdc-boot.\n"
        "\n"
        "stderr: where the parameters came from at start; at exit \"stopped after N cycles\".\n"
        "Exit status: 0 after SIGINT, SIGTERM or --cycles (the drive goes to IDLE and sends a zero\n"
        "TORQUE_CMD first); 1 on a socket error; 2 on a bad option, configuration, store or\n"
        "interface.\n"};
    size_t part;
    for (part = 0U; part < (sizeof(HELP) / sizeof(HELP[0])); ++part) {
        (void)fputs(HELP[part], stdout);
    }
}

/* What the boot log says of where the parameters came from. */
static const char *origin_text(hdc_store_origin origin)
{
    switch (origin) {
    case HDC_STORE_ORIGIN_LOADED:
        return "loaded from the store";
    case HDC_STORE_ORIGIN_REJECTED:
        return "REJECTED from the store: defaults; FAULT STORE until acknowledged (clear)";
    case HDC_STORE_ORIGIN_CORRUPT:
        return "CORRUPT store (no valid copy): defaults; FAULT STORE until acknowledged (clear)";
    case HDC_STORE_ORIGIN_RECOVERED:
        return "RECOVERED: one copy damaged, the other loaded (maybe older than the last save); "
               "FAULT STORE until acknowledged (clear)";
    case HDC_STORE_ORIGIN_DEFAULTS:
        return "defaults (the store is erased)";
    default:
        return "from the configuration (no store)";
    }
}

int main(int argc, char **argv)
{
    static hdc_drive drive;
    static timing_stats stats;
    static hdc_flash_file store_file;
    static hdc_drive_uds uds;
    float period_ns;
    hdc_flash store;
    hdc_config cfg;
    hdc_drive_limits limits;
    options o;
    struct sigaction sa;
    int fd;
    int rc;
    hdc_status st;

    rc = parse(argc, argv, &o);
    if (rc > 0) {
        print_help();
        return 0;
    }
    if (rc < 0) {
        (void)fputs("usage: hdc-drive [--interface IF] [--store FILE] [--mode follow|master] ...\n"
                    "       hdc-drive --help   (every option)\n", stderr);
        return 2;
    }
    if (o.config_path != NULL) {
        if (hdc_config_file_load(o.config_path, &cfg) != 0) {
            return 2;
        }
    } else {
        hdc_config_paper_defaults(&cfg);
    }
    hdc_drive_default_limits(&cfg, &limits);
    st = hdc_drive_init(&drive, &cfg, &limits);
    if (st != HDC_OK) {
        (void)fprintf(stderr, "hdc-drive: the drive refused the configuration: %s\n", hdc_status_name(st));
        return 2;
    }
    if (o.store_path != NULL) {
        if (o.config_path != NULL) {
            (void)fprintf(stderr, "hdc-drive: --store and --config exclude each other\n");
            return 2;
        }
        if (hdc_flash_file_open(&store_file, &store, o.store_path, 2048U, 2U)
            != (int)HDC_FLASH_OK) {
            (void)fprintf(stderr, "hdc-drive: cannot use %s as the parameter store\n", o.store_path);
            return 2;
        }
    }
    hdc_drive_boot(&drive, (o.store_path != NULL) ? &store : NULL);
    if ((o.meas_hold_max >= 0) /* over what the store or the configuration gave */
        && (hdc_params_write(&drive.cfg, &drive.limits, (uint16_t)HDC_PARAM_MEAS_HOLD_MAX,
                             (float)o.meas_hold_max, &st) != HDC_PARAM_OK)) {
        (void)fprintf(stderr, "hdc-drive: --meas-hold-max %ld refused: %s\n", o.meas_hold_max,
                hdc_status_name(st));
        return 2;
    }
    (void)fprintf(stderr, "hdc-drive: parameters %s\n", origin_text(drive.store_origin));
    fd = hdc_socketcan_open(o.ifname);
    if (fd < 0) {
        return 2;
    }
    (void)memset(&sa, 0, sizeof(sa));
    sa.sa_handler = on_signal;
    (void)sigaction(SIGINT, &sa, NULL);
    (void)sigaction(SIGTERM, &sa, NULL);
    (void)fprintf(stderr, "hdc-drive: on %s, %s mode, joint period %.0f us\n", o.ifname,
            o.master ? "cycle master" : "follower", (double)hdc_config_joint_period(&cfg) * 1e6);
    period_ns = hdc_config_joint_period(&cfg) * 1e9f;
    if (hdc_drive_uds_open(&uds, &o.boot, (uint32_t)HDC_BOOT_CONFIRM_CYCLES, (long long)period_ns,
                           &drive, now_ns()) != 0) {
        return 2;
    }
    rc = o.master ? run_master(fd, &drive, &uds, &o, &stats) : run_follow(fd, &drive, &uds, &o, &stats);
    hdc_drive_shutdown(&drive); /* zero torque before leaving */
    (void)flush_drive_tx(fd, &drive);
    if (!hdc_drive_uds_reset_due(&uds)) {
        (void)close(fd); /* a reset keeps it: hdc-boot goes on on the same bus */
    }
    if (o.store_path != NULL) {
        hdc_flash_file_close(&store_file);
    }
    write_stats(&o, &stats, &drive);
    (void)fprintf(stderr, "hdc-drive: stopped after %lu cycles, zero torque commanded\n", stats.cycles);
    if (hdc_drive_uds_reset_due(&uds)) {
        /* ECU reset or DSC 02: hdc-boot in this process, on the same bus descriptor */
        (void)hdc_drive_uds_reset(&uds, o.ifname, argc, argv);
        return 1;
    }
    return (rc == 0) ? 0 : 1;
}
