/* The arguments between hdc-boot and the image it starts (see boot_args.h). */
#define _POSIX_C_SOURCE 200809L
#include "boot_args.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static bool state_from_hex(const char *hex, hdc_boot_state_record *rec);

void hdc_boot_args_init(hdc_boot_args *b)
{
    (void)memset(b, 0, sizeof(*b));
    b->slot = HDC_BOOT_SLOT_NONE;
    b->cut_after_ops = -1;
}

static bool is_option(const char *a, const char *name)
{
    return strcmp(a, name) == 0;
}

int hdc_boot_args_take(hdc_boot_args *b, int argc, char *const argv[], int i)
{
    const char *a = argv[i];
    const char *v = ((i + 1) < argc) ? argv[i + 1] : NULL;
    if (strncmp(a, "--boot-", 7U) != 0) {
        return 0;
    }
    if (is_option(a, "--boot-cut-tear")) {
        b->cut_tear = true;
        return 1;
    }
    if (is_option(a, "--boot-flash-trace")) {
        b->flash_trace = true;
        return 1;
    }
    if (v == NULL) {
        (void)fprintf(stderr, "%s needs a value\n", a);
        return -1;
    }
    if (is_option(a, "--boot-slot")) {
        if ((strcmp(v, "A") != 0) && (strcmp(v, "B") != 0)) {
            (void)fprintf(stderr, "--boot-slot is A or B, not '%s'\n", v);
            return -1;
        }
        b->slot = (v[0] == 'A') ? HDC_BOOT_SLOT_A : HDC_BOOT_SLOT_B;
        b->booted = true;
    } else if (is_option(a, "--boot-flash")) {
        b->flash_path = v;
    } else if (is_option(a, "--boot-exe")) {
        b->boot_exe = v;
    } else if (is_option(a, "--boot-version")) {
        b->boot_version = v;
    } else if (is_option(a, "--boot-state")) {
        if (!state_from_hex(v, &b->state)) {
            (void)fprintf(stderr, "--boot-state needs %d hex digits (DID FD00)\n",
                    (int)HDC_BOOT_STATE_HEX);
            return -1;
        }
        b->have_state = true;
    } else if (is_option(a, "--boot-cut-after-ops")) {
        char *end = NULL;
        long n;
        errno = 0;
        n = strtol(v, &end, 10);
        if ((errno != 0) || (end == v) || (*end != '\0') || (n < -1L) || (n > 0x7FFFFFFFL)) {
            (void)fprintf(stderr, "--boot-cut-after-ops needs a whole number >= -1, not '%s'\n", v);
            return -1;
        }
        b->cut_after_ops = (int32_t)n;
    } else {
        (void)fprintf(stderr, "unknown option %s\n", a);
        return -1;
    }
    return 2;
}

bool hdc_boot_args_valid(const hdc_boot_args *b)
{
    const bool any = b->booted || (b->flash_path != NULL) || (b->boot_exe != NULL) || b->have_state;
    if (!any) {
        return true;
    }
    if (!b->booted || (b->flash_path == NULL) || (b->boot_exe == NULL) || !b->have_state) {
        (void)fprintf(stderr, "started by hdc-boot needs all of --boot-slot, --boot-flash, "
                        "--boot-exe and --boot-state (hdc-boot passes them)\n");
        return false;
    }
    return true;
}

void hdc_boot_argv_init(hdc_boot_argv *v)
{
    (void)memset(v, 0, sizeof(*v));
}

void hdc_boot_argv_add(hdc_boot_argv *v, const char *arg)
{
    /* execv takes char *const[]: each argument is copied into v's own text, so no const is
     * cast away and the vector outlives the strings it was made from */
    const size_t n = strlen(arg) + 1U;
    if ((v->argc >= ((int)HDC_BOOT_ARGV_MAX - 1)) || (n > (sizeof(v->text) - v->text_used))) {
        v->overflow = true;
        return;
    }
    (void)memcpy(&v->text[v->text_used], arg, n);
    v->argv[v->argc] = &v->text[v->text_used];
    v->text_used += n;
    v->argc++;
    v->argv[v->argc] = NULL;
}

/* The image's own arguments of argv (argv[1..]): every entry but the --boot-* options and
 * --interface with their values, appended to v. */
static void argv_own(hdc_boot_argv *v, int argc, char *const argv[])
{
    int i = 1;
    while (i < argc) {
        const char *a = argv[i];
        if ((strcmp(a, "--boot-cut-tear") == 0) || (strcmp(a, "--boot-flash-trace") == 0)) {
            i += 1;
        } else if ((strncmp(a, "--boot-", 7U) == 0) || (strcmp(a, "--interface") == 0)) {
            i += 2;
        } else {
            hdc_boot_argv_add(v, a);
            i += 1;
        }
    }
}

int hdc_boot_args_reset(const hdc_boot_args *b, const char *ifname, bool programming,
                        int32_t cut_left, int argc, char *const argv[])
{
    hdc_boot_argv v;
    hdc_boot_argv_init(&v);
    hdc_boot_argv_add(&v, b->boot_exe);
    hdc_boot_argv_add(&v, "--interface");
    hdc_boot_argv_add(&v, ifname);
    hdc_boot_argv_add(&v, "--flash");
    hdc_boot_argv_add(&v, b->flash_path);
    if (programming) {
        hdc_boot_argv_add(&v, "--programming");
    }
    if (cut_left >= 0) {
        (void)snprintf(v.number, sizeof(v.number), "%ld", (long)cut_left);
        hdc_boot_argv_add(&v, "--cut-after-ops");
        hdc_boot_argv_add(&v, v.number);
        if (b->cut_tear) {
            hdc_boot_argv_add(&v, "--cut-tear");
        }
    }
    if (b->flash_trace) {
        hdc_boot_argv_add(&v, "--flash-trace");
    }
    hdc_boot_argv_add(&v, "--");
    argv_own(&v, argc, argv);
    if (v.overflow) {
        (void)fprintf(stderr, "reset: more than %d arguments to pass to hdc-boot\n",
                (int)HDC_BOOT_ARGV_MAX - 1);
        return -1;
    }
    (void)fflush(NULL);
    (void)execv(b->boot_exe, v.argv);
    (void)fprintf(stderr, "reset: cannot exec hdc-boot %s: %s\n", b->boot_exe, strerror(errno));
    return -1;
}


static uint32_t get_u32(const uint8_t *p)
{
    return ((uint32_t)p[0] << 24) | ((uint32_t)p[1] << 16) | ((uint32_t)p[2] << 8) | (uint32_t)p[3];
}

void hdc_boot_state_hex(const hdc_boot_state_record *rec, char hex[HDC_BOOT_STATE_HEX + 1])
{
    static const char HEX_DIGITS[] = "0123456789abcdef";
    uint8_t bytes[HDC_BOOT_STATE_DID_BYTES];
    uint32_t i;
    hdc_boot_state_encode(rec, bytes);
    for (i = 0U; i < (uint32_t)HDC_BOOT_STATE_DID_BYTES; ++i) {
        hex[2U * i] = HEX_DIGITS[bytes[i] >> 4];
        hex[(2U * i) + 1U] = HEX_DIGITS[bytes[i] & 0x0FU];
    }
    hex[HDC_BOOT_STATE_HEX] = '\0';
}

static int hex_value(char c)
{
    if ((c >= '0') && (c <= '9')) {
        return c - '0';
    }
    if ((c >= 'a') && (c <= 'f')) {
        return (c - 'a') + 10;
    }
    if ((c >= 'A') && (c <= 'F')) {
        return (c - 'A') + 10;
    }
    return -1;
}

/* FD00 from the 64 hex digits of --boot-state (boot_state_did.h's layout); false if hex is
 * not exactly that, or does not encode back to the same bytes. */
static bool state_from_hex(const char *hex, hdc_boot_state_record *rec)
{
    uint8_t bytes[HDC_BOOT_STATE_DID_BYTES];
    uint32_t i;
    uint32_t s;
    if (strlen(hex) != (size_t)HDC_BOOT_STATE_HEX) {
        return false;
    }
    for (i = 0U; i < (uint32_t)HDC_BOOT_STATE_DID_BYTES; ++i) {
        const int hi = hex_value(hex[2U * i]);
        const int lo = hex_value(hex[(2U * i) + 1U]);
        if ((hi < 0) || (lo < 0)) {
            return false;
        }
        bytes[i] = (uint8_t)(((uint32_t)hi << 4) | (uint32_t)lo);
    }
    /* the layout of boot_state_did.h, big-endian */
    rec->running_slot = bytes[0];
    rec->run_state = bytes[1];
    rec->target_slot = bytes[2];
    rec->last_refusal = bytes[3];
    rec->target_base = get_u32(&bytes[4]);
    for (s = 0U; s < 2U; ++s) {
        const uint8_t *p = &bytes[8U + (12U * s)];
        rec->slot[s].cls = p[0];
        rec->slot[s].reason = p[1];
        rec->slot[s].marks = p[2];
        rec->slot[s].version_code = get_u32(&p[4]);
        rec->slot[s].sequence = get_u32(&p[8]);
    }
    {   /* a decode that does not re-encode to the same bytes is not FD00 */
        uint8_t again[HDC_BOOT_STATE_DID_BYTES];
        hdc_boot_state_encode(rec, again);
        return memcmp(again, bytes, sizeof(bytes)) == 0;
    }
}

void hdc_boot_native_uid(uint8_t uid[12])
{
    char text[64];
    FILE *f = fopen("/etc/machine-id", "r");
    uint32_t i;
    (void)memset(uid, 0, 12U);
    (void)memset(text, 0, sizeof(text));
    if (f == NULL) {
        return;
    }
    if (fgets(text, (int)sizeof(text), f) == NULL) {
        text[0] = '\0';
    }
    (void)fclose(f);
    for (i = 0U; i < 12U; ++i) {
        const int hi = hex_value(text[2U * i]);
        const int lo = (hi >= 0) ? hex_value(text[(2U * i) + 1U]) : -1;
        if (lo < 0) {
            return;
        }
        uid[i] = (uint8_t)(((uint32_t)hi << 4) | (uint32_t)lo);
    }
}

