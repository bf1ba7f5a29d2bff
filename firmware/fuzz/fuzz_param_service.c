/* libFuzzer harness: the parameter service (PARAM_REQUEST -> PARAM_RESPONSE) and the stored
 * form of a parameter set, from every drive state.
 *
 * Input: a start state (fuzz_start), then operations (low nibble what, high nibble argument):
 *   0-7   a PARAM_REQUEST from the host: op (read, write, save, restore defaults) = nibble & 3,
 *         a table parameter (or any id) and a value weighted to the table (param_choice.h)
 *   8     plant cycles (a RUNNING drive stays running: live writes meet the controller)
 *   9     DRIVE_COMMAND (ARM, START, DISARM, CLEAR_FAULT: the state decides what is locked)
 *   10    a PARAM_REQUEST frame of any bytes and DLC, E2E-protected or not
 *   11    the last request again (stale: answered STALE, never executed)
 *   12    power cycle: the drive boots on what its store holds; or (argument >= 8) a port's
 *         configuration (hdc_drive_init of fuzzed limits, torque limit, joint ratio)
 *   13    hdc_params_deserialise of bytes: any, or a stored set with values or count changed
 *   14    a SAVE with the power cut after n flash operations (torn or not), then a reboot
 *   15    a write and a read-back of the same parameter
 * Checked, besides everything the safety monitor checks on every call:
 *   - after every call the running set validates (hdc_params_validate == HDC_OK), and while
 *     RUNNING the controller runs exactly the drive's set (a live write is retuned in);
 *   - every new request is answered once, naming its request number and op; a stale one is
 *     answered STALE and changes nothing;
 *   - a refused write changes nothing; an accepted one reads back as the answer's value and,
 *     while ARMED or RUNNING, is of a live parameter; E_STATE exactly for a locked parameter;
 *   - an accepted SAVE leaves on the medium exactly the running set, with the sequence the
 *     answer names; a power cut leaves the old or the new set; after a reboot the drive runs
 *     a set that was saved (or the defaults when none survived), its store_state says which;
 *   - RESTORE_DEFAULTS gives the table's defaults;
 *   - hdc_drive_init takes a port's configuration exactly when the drive's rules hold;
 *   - a stored set that deserialises validates and comes back the same through serialise;
 *     a refused one changes nothing. */
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "drive_bench.h"
#include "fuzz_input.h"
#include "hdc_can.h"
#include "hdc_can_e2e.h"
#include "param_choice.h"
#include "param_service.h"
#include "param_store.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

typedef struct {
    uint8_t bytes[HDC_PARAMS_STORED_BYTES];
    uint32_t length;
} stored_set;

/* What a reboot may find: the last set saved for sure, and one a cut save may have left. */
typedef struct {
    bool saved;         /* a set is on the medium (else the defaults come back) */
    stored_set last;
    bool maybe;         /* a save was cut: this one may have made it */
    stored_set attempted;
} store_history;

typedef struct {
    fuzz_bench b;
    store_history history;
    stored_set defaults;
    uint8_t last_op; /* of the last request, for a stale repeat */
    uint8_t last_id;
    float last_value;
} param_run;

static void set_of(const hdc_config *cfg, const hdc_drive_limits *limits, stored_set *s)
{
    s->length = hdc_params_serialise(cfg, limits, s->bytes, (uint32_t)sizeof s->bytes);
}

static bool same_set(const stored_set *a, const stored_set *b)
{
    return a->length == b->length && memcmp(a->bytes, b->bytes, a->length) == 0;
}

static void check_running_set(const fuzz_bench *b)
{
    const hdc_drive *d = &b->drive;
    if (hdc_params_validate(&d->cfg, &d->limits) != HDC_OK) {
        fuzz_violation(d, "the running parameter set does not validate");
    }
    if (d->state == HDC_DRIVE_RUNNING) {
        stored_set drive_set, controller_set;
        set_of(&d->cfg, &d->limits, &drive_set);
        set_of(&d->ctl.cfg, &d->limits, &controller_set);
        if (!same_set(&drive_set, &controller_set)) {
            fuzz_violation(d, "the running controller does not run the drive's parameters");
        }
    }
}

/* The one PARAM_RESPONSE of the last call, or false. */
static bool response_of(const fuzz_bench *b, struct hdc_can_param_response_t *r)
{
    unsigned i, n = 0U;
    for (i = 0U; i < b->monitor.out_count; ++i) {
        const hdc_can_frame *f = &b->monitor.out[i];
        if (f->id == (uint32_t)HDC_CAN_ID_PARAM_RESPONSE) {
            if (hdc_can_param_response_unpack(r, f->data, f->dlc) != 0) {
                fuzz_violation(&b->drive, "PARAM_RESPONSE does not unpack");
            }
            n++;
        }
    }
    if (n > 1U) {
        fuzz_violation(&b->drive, "one request answered more than once");
    }
    return n == 1U;
}

static bool locked(hdc_drive_state s)
{
    return s == HDC_DRIVE_ARMED || s == HDC_DRIVE_RUNNING;
}

static void check_write(const param_run *r, const struct hdc_can_param_response_t *resp,
                        hdc_drive_state before, const stored_set *set_before,
                        const hdc_drive_limits *limits_before, uint8_t id)
{
    const hdc_drive *d = &r->b.drive;
    const hdc_param_info *info = hdc_param_find(id);
    stored_set now;
    set_of(&d->cfg, &d->limits, &now);
    if ((resp->status == (uint8_t)HDC_PARAM_E_STATE)
        != (info != NULL && (info->flags & (uint8_t)HDC_PARAM_FLAG_LIVE) == 0U && locked(before))) {
        fuzz_violation(d, "E_STATE is not exactly a locked parameter in ARMED or RUNNING");
    }
    if (resp->status != (uint8_t)HDC_PARAM_OK) {
        if (!same_set(&now, set_before) || memcmp(limits_before, &d->limits, sizeof *limits_before) != 0) {
            fuzz_violation(d, "a refused write changed the parameters");
        }
        return;
    }
    {
        float v = 0.0f;
        if (info == NULL || (info->flags & (uint8_t)HDC_PARAM_FLAG_READ_ONLY) != 0U
            || !hdc_param_get(&d->cfg, &d->limits, id, &v)) {
            fuzz_violation(d, "a write to an unknown or read-only parameter was accepted");
        }
        if (memcmp(&v, &resp->value, sizeof v) != 0) {
            fuzz_violation(d, "an accepted write does not read back as its answer");
        }
        if (hdc_param_check_value(info, v) != HDC_PARAM_OK) {
            fuzz_violation(d, "an accepted write holds a value its descriptor refuses");
        }
    }
}

static void check_save(param_run *r, const struct hdc_can_param_response_t *resp,
                       hdc_drive_state before, bool cut)
{
    const hdc_drive *d = &r->b.drive;
    stored_set now, on_medium;
    uint32_t sequence = 0U;
    set_of(&d->cfg, &d->limits, &now);
    if (locked(before) != (resp->status == (uint8_t)HDC_PARAM_E_STATE)) {
        fuzz_violation_of(d, "SAVE in state %d answered %u: E_STATE must be exactly ARMED or RUNNING",
                          (int)before, (unsigned)resp->status);
    }
    if (!r->b.has_store) {
        if (resp->status == (uint8_t)HDC_PARAM_OK) {
            fuzz_violation(d, "SAVE accepted without a store");
        }
        return;
    }
    if (resp->status == (uint8_t)HDC_PARAM_OK) {
        if (hdc_store_load(&r->b.store, on_medium.bytes, (uint32_t)sizeof on_medium.bytes,
                           &on_medium.length, &sequence) != HDC_STORE_OK
            || !same_set(&on_medium, &now)) {
            fuzz_violation(d, "an accepted SAVE did not leave the running set on the medium");
        }
        if ((float)sequence != resp->value || d->store_sequence != sequence) {
            fuzz_violation(d, "SAVE's answer does not name the sequence on the medium");
        }
        if (d->store_origin != HDC_STORE_ORIGIN_SAVED
            || (d->fault_bits & (uint16_t)HDC_FAULT_STORE) != 0U) {
            fuzz_violation(d, "an accepted SAVE did not answer the STORE fault");
        }
        r->history.saved = true;
        r->history.last = now;
        r->history.maybe = false;
    } else if (cut && resp->status == (uint8_t)HDC_PARAM_E_STORAGE) {
        r->history.maybe = true;
        r->history.attempted = now;
    }
}

/* A power cycle: the drive runs a set that was saved, or the defaults when none was (or a cut
 * left none); its store_state says which, and a doubtful store latches FAULT STORE. */
static void reboot(param_run *r)
{
    const hdc_drive *d = &r->b.drive;
    const store_history *h = &r->history;
    stored_set now;
    bool saved_set;
    fuzz_bench_reboot(&r->b);
    check_running_set(&r->b);
    if (!r->b.has_store) {
        return;
    }
    set_of(&d->cfg, &d->limits, &now);
    saved_set = (h->saved && same_set(&now, &h->last)) || (h->maybe && same_set(&now, &h->attempted));
    switch (d->store_origin) {
    case HDC_STORE_ORIGIN_LOADED:
    case HDC_STORE_ORIGIN_RECOVERED:
        if (!saved_set) {
            fuzz_violation(d, "a reboot loaded a set that was never saved");
        }
        break;
    case HDC_STORE_ORIGIN_DEFAULTS:
    case HDC_STORE_ORIGIN_CORRUPT:
    case HDC_STORE_ORIGIN_REJECTED:
        if (!same_set(&now, &r->defaults)) {
            fuzz_violation(d, "a store without a usable set did not boot on the defaults");
        }
        if (h->saved) { /* a cut save never touches the newest valid copy */
            fuzz_violation(d, "a saved set was lost");
        }
        break;
    default:
        fuzz_violation(d, "store_state after boot is not a boot origin");
        break;
    }
    /* what came back is what the medium holds now: a cut save's set made it or never will */
    if (h->maybe && same_set(&now, &h->attempted)
        && (d->store_origin == HDC_STORE_ORIGIN_LOADED || d->store_origin == HDC_STORE_ORIGIN_RECOVERED)) {
        r->history.saved = true;
        r->history.last = now;
    }
    r->history.maybe = false;
    if ((d->state == HDC_DRIVE_FAULT)
        != (d->store_origin == HDC_STORE_ORIGIN_REJECTED || d->store_origin == HDC_STORE_ORIGIN_CORRUPT
            || d->store_origin == HDC_STORE_ORIGIN_RECOVERED)) {
        fuzz_violation(d, "FAULT STORE at boot is not exactly a doubtful store");
    }
}

static void request(param_run *r, uint8_t op, uint8_t id, float value, bool cut)
{
    fuzz_bench *b = &r->b;
    const hdc_drive_state before = b->drive.state;
    const uint32_t number = b->host.number[HDC_RX_PARAM];
    const hdc_drive_limits limits_before = b->drive.limits;
    struct hdc_can_param_response_t resp;
    stored_set set_before;
    set_of(&b->drive.cfg, &b->drive.limits, &set_before);
    r->last_op = op;
    r->last_id = id;
    r->last_value = value;
    fuzz_bench_send(b, fuzz_host_param(&b->host, op, id, value));
    check_running_set(b);
    if (!response_of(b, &resp)) {
        if (before != HDC_DRIVE_BOOT) {
            fuzz_violation(&b->drive, "a new request was not answered");
        }
        return;
    }
    if (resp.request != (uint16_t)(number & 0x3FFFU) || resp.op != op) {
        fuzz_violation(&b->drive, "an answer does not name its request");
    }
    switch (op) {
    case HDC_CAN_PARAM_REQUEST_OP_WRITE_CHOICE:
        check_write(r, &resp, before, &set_before, &limits_before, id);
        break;
    case HDC_CAN_PARAM_REQUEST_OP_SAVE_CHOICE:
        check_save(r, &resp, before, cut);
        break;
    case HDC_CAN_PARAM_REQUEST_OP_RESTORE_DEFAULTS_CHOICE: {
        stored_set now;
        set_of(&b->drive.cfg, &b->drive.limits, &now);
        if (resp.status == (uint8_t)HDC_PARAM_OK
            && (!same_set(&now, &r->defaults) || b->drive.store_origin != HDC_STORE_ORIGIN_DEFAULTS)) {
            fuzz_violation(&b->drive, "RESTORE_DEFAULTS did not restore the defaults");
        }
        if (locked(before) != (resp.status == (uint8_t)HDC_PARAM_E_STATE)) {
            fuzz_violation(&b->drive, "RESTORE_DEFAULTS refused for its state exactly when locked");
        }
        break;
    }
    default: { /* READ */
        float v = 0.0f;
        if (resp.status == (uint8_t)HDC_PARAM_OK && hdc_param_get(&b->drive.cfg, &b->drive.limits, id, &v)
            && memcmp(&v, &resp.value, sizeof v) != 0) {
            fuzz_violation(&b->drive, "READ does not answer the running value");
        }
        if ((resp.status == (uint8_t)HDC_PARAM_E_UNKNOWN) != (hdc_param_find(id) == NULL)) {
            fuzz_violation(&b->drive, "READ answers UNKNOWN exactly for ids not in the table");
        }
        break;
    }
    }
}

static void stale_request(param_run *r)
{
    fuzz_bench *b = &r->b;
    stored_set set_before, now;
    struct hdc_can_param_response_t resp;
    /* stale only for a drive that took a request since it booted (the first one is adopted) */
    const bool stale = b->drive.state != HDC_DRIVE_BOOT && b->drive.rx[HDC_RX_PARAM].synced;
    if (!stale) {
        return; /* it would be adopted and executed: a new request, not a stale one */
    }
    set_of(&b->drive.cfg, &b->drive.limits, &set_before);
    fuzz_host_skip(&b->host, HDC_RX_PARAM, 0xFFFFFFU); /* the last number again */
    fuzz_bench_send(b, fuzz_host_param(&b->host, r->last_op, r->last_id, r->last_value));
    check_running_set(b);
    set_of(&b->drive.cfg, &b->drive.limits, &now);
    if (!same_set(&now, &set_before)) {
        fuzz_violation(&b->drive, "a stale request changed the parameters");
    }
    if (!response_of(b, &resp) || resp.status != (uint8_t)HDC_CAN_PARAM_RESPONSE_STATUS_STALE_CHOICE) {
        fuzz_violation(&b->drive, "a stale request was not answered STALE");
    }
}

/* A frame of fuzz bytes that passes E2E is executed like any request: a SAVE it makes is on
 * the medium, and a later reboot must find that set. */
static void note_save(param_run *r)
{
    struct hdc_can_param_response_t resp;
    if (response_of(&r->b, &resp) && resp.op == HDC_CAN_PARAM_RESPONSE_OP_SAVE_CHOICE
        && resp.status == (uint8_t)HDC_PARAM_OK) {
        r->history.saved = true;
        set_of(&r->b.drive.cfg, &r->b.drive.limits, &r->history.last);
        r->history.maybe = false;
    }
}

static void raw_request(param_run *r, fuzz_input *in, uint8_t arg)
{
    hdc_can_frame f;
    memset(&f, 0, sizeof f);
    f.id = HDC_CAN_ID_PARAM_REQUEST;
    f.dlc = (arg & 1U) != 0U ? (uint8_t)(fuzz_u8(in) & 0x0FU) : (uint8_t)8U;
    fuzz_bytes(in, f.data, sizeof f.data);
    if ((arg & 2U) != 0U) {
        fuzz_host_protect(&r->b.host, &f);
    }
    fuzz_bench_receive(&r->b, &f);
    check_running_set(&r->b);
    note_save(r);
    if (hdc_e2e_status_usable(r->b.drive.rx[HDC_RX_PARAM].last_status)) {
        /* the drive took the fuzz frame's number: the host resumes after it, as a host does
         * from a STALE answer */
        r->b.host.number[HDC_RX_PARAM] = r->b.drive.rx[HDC_RX_PARAM].last_request + 1U;
    }
}

/* The stored form: a set that deserialises validates and survives serialise; a refused one
 * leaves its target alone. */
static void deserialise(const param_run *r, fuzz_input *in, uint8_t arg)
{
    uint8_t buf[HDC_PARAMS_STORED_BYTES + 16U];
    uint32_t len;
    hdc_config cfg;
    hdc_drive_limits limits;
    stored_set before, after, again;
    hdc_status why = HDC_OK;
    uint16_t skipped = 0U;
    hdc_params_defaults(&cfg, &limits);
    set_of(&cfg, &limits, &before);
    if ((arg & 3U) == 0U) {
        len = (uint32_t)fuzz_u16(in) % (uint32_t)sizeof buf;
        fuzz_bytes(in, buf, len);
    } else {
        unsigned k;
        const unsigned patches = 1U + (arg >> 2);
        set_of(&r->b.drive.cfg, &r->b.drive.limits, &after);
        memcpy(buf, after.bytes, after.length);
        len = after.length;
        for (k = 0U; k < patches && len > 4U; ++k) { /* an entry's id or value replaced */
            const unsigned entry = (unsigned)fuzz_u8(in) % ((unsigned)(len - 4U) / 6U);
            uint8_t *e = &buf[4U + 6U * entry];
            if ((arg & 3U) == 1U) {
                const uint8_t id = fuzz_param_id(in);
                const float v = fuzz_param_value(in, id);
                e[0] = id;
                e[1] = 0U;
                memcpy(&e[2], &v, sizeof v); /* little-endian host, like the stored form */
            } else {
                fuzz_bytes(in, e, 6U);
            }
        }
        if ((arg & 3U) == 3U) { /* the header's count or the length disagree */
            buf[2] = fuzz_u8(in);
            len = (uint32_t)fuzz_u16(in) % (uint32_t)sizeof buf;
        }
    }
    if (hdc_params_deserialise(buf, len, &cfg, &limits, &skipped, &why) == HDC_PARAM_OK) {
        hdc_config cfg2;
        hdc_drive_limits limits2;
        if (hdc_params_validate(&cfg, &limits) != HDC_OK) {
            fuzz_violation(&r->b.drive, "a deserialised set does not validate");
        }
        set_of(&cfg, &limits, &after);
        hdc_params_defaults(&cfg2, &limits2);
        if (hdc_params_deserialise(after.bytes, after.length, &cfg2, &limits2, 0, 0) != HDC_PARAM_OK) {
            fuzz_violation(&r->b.drive, "a serialised set does not deserialise");
        }
        set_of(&cfg2, &limits2, &again);
        if (!same_set(&after, &again)) {
            fuzz_violation(&r->b.drive, "serialise and deserialise do not round-trip");
        }
    } else {
        set_of(&cfg, &limits, &after);
        if (!same_set(&before, &after)) {
            fuzz_violation(&r->b.drive, "a refused stored set changed its target");
        }
    }
}

static bool in_table(uint16_t id, float value)
{
    const hdc_param_info *info = hdc_param_find(id);
    return info != NULL && value >= info->min && value <= info->max;
}

/* A port's own configuration (hdc_drive_init: no write path in between): taken exactly when
 * the drive's rules hold (the limits and the joint ratio within the table, the ratio a
 * divisor of the SYNC count, tau_max within the wire's range), refused with the reason. */
static void port_configuration(const param_run *r, fuzz_input *in, uint8_t arg)
{
    hdc_drive drive;
    hdc_config cfg;
    hdc_drive_limits limits;
    hdc_status st;
    bool drive_rules;
    hdc_params_defaults(&cfg, &limits);
    limits.meas_hold_max = fuzz_u16(in);
    limits.force_max_age = fuzz_u16(in);
    limits.setpoint_max_age = fuzz_u16(in);
    limits.sync_timeout_cycles = fuzz_u16(in);
    limits.start_timeout = fuzz_u16(in);
    if ((arg & 1U) != 0U) {
        cfg.sliding.tau_max[fuzz_u8(in) & 1U] = (real_t)fuzz_f32(in);
    }
    if ((arg & 2U) != 0U) {
        cfg.joint_ratio = fuzz_u16(in);
    }
    st = hdc_drive_init(&drive, &cfg, &limits);
    drive_rules = in_table(HDC_PARAM_MEAS_HOLD_MAX, limits.meas_hold_max)
                  && in_table(HDC_PARAM_FORCE_MAX_AGE, limits.force_max_age)
                  && in_table(HDC_PARAM_SETPOINT_MAX_AGE, limits.setpoint_max_age)
                  && in_table(HDC_PARAM_SYNC_TIMEOUT_CYCLES, limits.sync_timeout_cycles)
                  && in_table(HDC_PARAM_START_TIMEOUT, limits.start_timeout)
                  && in_table(HDC_PARAM_JOINT_RATIO, cfg.joint_ratio)
                  && (uint32_t)HDC_SYNC_CYCLE_MODULUS % cfg.joint_ratio == 0U
                  && cfg.sliding.tau_max[0] <= (real_t)HDC_TORQUE_WIRE_LIMIT_NM
                  && cfg.sliding.tau_max[1] <= (real_t)HDC_TORQUE_WIRE_LIMIT_NM;
    if (st == HDC_OK && !drive_rules) {
        fuzz_violation(&r->b.drive, "the drive took a configuration its rules refuse");
    }
    if (st == HDC_OK && hdc_params_validate(&drive.cfg, &drive.limits) != HDC_OK) {
        fuzz_violation(&r->b.drive, "the drive took a configuration that does not validate");
    }
    if (st != HDC_OK && drive_rules && hdc_config_validate(&cfg) == HDC_OK) {
        fuzz_violation_of(&r->b.drive, "the drive refused a valid configuration (%d)", (int)st);
    }
}

static void cut_save(param_run *r, fuzz_input *in, uint8_t arg)
{
    if (!r->b.has_store) {
        return;
    }
    hdc_ram_flash_cut_after(&r->b.medium, (int32_t)(fuzz_u8(in) % 24U), (arg & 1U) != 0U);
    request(r, HDC_CAN_PARAM_REQUEST_OP_SAVE_CHOICE, 0U, 0.0f, true);
    reboot(r);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    param_run r;
    fuzz_input in;
    hdc_config cfg;
    hdc_drive_limits limits;
    fuzz_input_init(&in, data, size);
    memset(&r, 0, sizeof r);
    hdc_params_defaults(&cfg, &limits);
    set_of(&cfg, &limits, &r.defaults);
    fuzz_bench_start(&r.b, (fuzz_start)(fuzz_u8(&in) % (uint8_t)FUZZ_START_COUNT));
    check_running_set(&r.b);
    while (fuzz_input_more(&in)) {
        const uint8_t op = fuzz_u8(&in);
        const uint8_t arg = (uint8_t)(op >> 4);
        switch (op & 0x0FU) {
        case 8U: {
            unsigned i;
            const uint8_t flags = fuzz_u8(&in);
            for (i = 0U; i <= arg; ++i) {
                fuzz_bench_cycle(&r.b, flags, 1U);
                check_running_set(&r.b);
            }
            break;
        }
        case 9U:
            fuzz_bench_command(&r.b, (uint8_t)(arg & 3U));
            check_running_set(&r.b);
            break;
        case 10U:
            raw_request(&r, &in, arg);
            break;
        case 11U:
            stale_request(&r);
            break;
        case 12U:
            if (arg < 8U) {
                reboot(&r);
            } else {
                port_configuration(&r, &in, arg);
            }
            break;
        case 13U:
            deserialise(&r, &in, arg);
            break;
        case 14U:
            cut_save(&r, &in, arg);
            break;
        case 15U: {
            const uint8_t id = fuzz_param_id(&in);
            request(&r, HDC_CAN_PARAM_REQUEST_OP_WRITE_CHOICE, id, fuzz_param_value(&in, id), false);
            request(&r, HDC_CAN_PARAM_REQUEST_OP_READ_CHOICE, id, 0.0f, false);
            break;
        }
        default: {
            const uint8_t id = fuzz_param_id(&in);
            request(&r, (uint8_t)(op & 3U), id, fuzz_param_value(&in, id), false);
            break;
        }
        }
    }
    return 0;
}
