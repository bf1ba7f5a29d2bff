/* What hdc-boot tells the image it starts, and how that image resets back into hdc-boot: the
 * native port's stand-in for the STM32's mailbox and boot info block (design 3.2, "Native").
 *
 * hdc-boot fexecve()s the verified slot with the image's own arguments, then
 *   --interface IF --boot-slot A|B --boot-flash FILE --boot-exe PATH --boot-state HEX64
 *   --boot-version TEXT [--boot-cut-after-ops N [--boot-cut-tear]] [--boot-flash-trace]
 * (--boot-state: DID FD00 as hdc-boot decided it, 32 bytes in hex; the cut options carry what
 * is left of a power-cut count, boot_cut.h). An ECU reset, and DSC 02 (with --programming), is
 *   execv(PATH, "--interface IF --flash FILE [--programming] [--cut-after-ops N [--cut-tear]]
 *                [--flash-trace] -- <the image's own arguments>")
 * in the same process: the same PID keeps the bus descriptor, and a power cut stays one
 * SIGKILL of that PID. Started without --boot-slot an image runs as before, on its own. */
#ifndef HDC_BOOT_ARGS_H
#define HDC_BOOT_ARGS_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "boot_map.h"
#include "boot_state_did.h"

enum {
    HDC_BOOT_ARGV_MAX = 96,        /* arguments of an exec, the terminating NULL included */
    HDC_BOOT_STATE_HEX = 64,       /* FD00 in hex */
    HDC_BOOT_NUMBER_CHARS = 16,
    HDC_BOOT_ARGV_TEXT = 16384     /* the arguments' text, NULs included */
};

typedef struct {
    bool booted;                   /* --boot-slot given: started by hdc-boot */
    hdc_boot_slot slot;
    const char *flash_path;
    const char *boot_exe;
    const char *boot_version;      /* F180 */
    bool have_state;
    hdc_boot_state_record state;   /* FD00 at start-up */
    int32_t cut_after_ops;         /* -1: no cut armed */
    bool cut_tear;
    bool flash_trace;
} hdc_boot_args;

/* An argument vector under construction, with room for the texts it points to. */
typedef struct {
    char *argv[HDC_BOOT_ARGV_MAX];
    int argc;
    char text[HDC_BOOT_ARGV_TEXT]; /* copies of the arguments argv points to */
    size_t text_used;
    bool overflow;                 /* an argument did not fit: do not exec */
    char number[HDC_BOOT_NUMBER_CHARS];
    char state_hex[HDC_BOOT_STATE_HEX + 1];
} hdc_boot_argv;

void hdc_boot_args_init(hdc_boot_args *b);

/* If argv[i] is a --boot-* option, take it: returns how many entries it used (1 or 2); 0 if it
 * is not one; -1 if its value is missing or bad (a message on stderr). */
int hdc_boot_args_take(hdc_boot_args *b, int argc, char *const argv[], int i);

/* After parsing: either no --boot-* option, or all of slot, flash, exe and state (stderr says
 * which is missing). */
bool hdc_boot_args_valid(const hdc_boot_args *b);

void hdc_boot_argv_init(hdc_boot_argv *v);
void hdc_boot_argv_add(hdc_boot_argv *v, const char *arg);

/* Reset into hdc-boot (programming: its programming session; cut_left: boot_cut_left() of the
 * running medium). Only returns on failure: -1, with a message on stderr. */
int hdc_boot_args_reset(const hdc_boot_args *b, const char *ifname, bool programming,
                        int32_t cut_left, int argc, char *const argv[]);

/* FD00 as 64 hex digits (the layout of boot_state_did.h), for --boot-state. */
void hdc_boot_state_hex(const hdc_boot_state_record *rec, char hex[HDC_BOOT_STATE_HEX + 1]);

/* The native device UID (DID F18C, part of the seed): the first 12 bytes of /etc/machine-id
 * read as hex, zeros where it is missing. hdc-boot and the image read the same file. */
void hdc_boot_native_uid(uint8_t uid[12]);

#endif
