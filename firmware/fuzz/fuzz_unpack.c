/* libFuzzer harness: every generated unpack function (firmware/protocol/generated/hdc_can.c),
 * and the E2E profile-2 check of the same bytes.
 *
 * Input: a message (one byte, an index into unpack_cases.h's table of every DBC message),
 * then the frame's bytes, any number of them. The bytes are passed where the input ends, so
 * AddressSanitizer sees any read past the given size. Checked, for each message:
 *   - unpack succeeds exactly when the size is at least the message's length, and reads
 *     nothing past the length (bytes after it do not change the result);
 *   - every unpacked signal lies within its bit width (sign- or zero-extended);
 *   - pack(unpack(x)) is x with the bits that belong to no signal cleared, exactly the bits
 *     pack(unpack(all ones)) sets; unpack(pack(m)) is m again;
 *   - pack refuses a buffer shorter than the length and then writes nothing, and never
 *     writes past the length;
 *   - E2E: the CRC is CRC-8H2F over bytes 1.. and the data ID (computed again here); a fresh
 *     receiver takes the frame exactly when its CRC is right, refuses a wrong length, and
 *     takes what protect produced, then the next protected frame as OK; a cycle-bound
 *     stream's frame carries its cycle (counter, stamp, the epoch in the CRC) and is taken
 *     once by a receiver of that cycle. */
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "e2e_p02.h"
#include "hdc_can.h"
#include "hdc_can_e2e.h"
#include "safety_monitor.h"
#include "unpack_cases.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

/* every message of the DBC has a case: a new message needs gen_unpack_cases.py run */
typedef char every_dbc_message_has_a_case[HDC_FUZZ_MESSAGE_COUNT == HDC_CAN_E2E_FRAME_COUNT ? 1 : -1];

#define AS_MEMBER(msg, id, len) struct hdc_can_##msg##_t msg;
typedef union {
    HDC_FUZZ_MESSAGES(AS_MEMBER)
} any_message;

#define AS_ENUM(msg, id, len) CASE_##msg,
typedef enum { HDC_FUZZ_MESSAGES(AS_ENUM) CASE_COUNT } case_id;

/* One message's functions, dispatched by switch: a const table of function pointers would be
 * relocated data in a PIC build, which the firmware's no-mutable-globals rule refuses. */
typedef struct {
    case_id id;
    const char *label;
    uint32_t frame_id;
    size_t length;
} message_case;

static message_case case_of(unsigned index)
{
    message_case c = {CASE_COUNT, "", 0U, 0U};
#define AS_INFO(msg, fid, len)                                                           \
    case CASE_##msg:                                                                     \
        c.id = CASE_##msg;                                                               \
        c.label = #msg;                                                                  \
        c.frame_id = (fid);                                                              \
        c.length = (len);                                                                \
        break;
    switch ((case_id)index) {
        HDC_FUZZ_MESSAGES(AS_INFO)
    default:
        break;
    }
    return c;
}

static int unpack_any(const message_case *c, any_message *dst, const uint8_t *src, size_t size)
{
#define AS_UNPACK(msg, fid, len)                                                         \
    case CASE_##msg:                                                                     \
        return hdc_can_##msg##_unpack(&dst->msg, src, size);
    switch (c->id) {
        HDC_FUZZ_MESSAGES(AS_UNPACK)
    default:
        return -1;
    }
}

static int pack_any(const message_case *c, uint8_t *dst, const any_message *src, size_t size)
{
#define AS_PACK(msg, fid, len)                                                           \
    case CASE_##msg:                                                                     \
        return hdc_can_##msg##_pack(dst, &src->msg, size);
    switch (c->id) {
        HDC_FUZZ_MESSAGES(AS_PACK)
    default:
        return -1;
    }
}

static bool in_width_any(const message_case *c, const any_message *m)
{
#define AS_WIDTH(msg, fid, len)                                                          \
    case CASE_##msg:                                                                     \
        return hdc_fuzz_##msg##_in_width(&m->msg);
    switch (c->id) {
        HDC_FUZZ_MESSAGES(AS_WIDTH)
    default:
        return false;
    }
}

enum { GUARD = 8, SENTINEL = 0xA5 };

static void fail(const message_case *c, const char *what)
{
    char text[160];
    (void)snprintf(text, sizeof text, "%s: %s", c->label, what);
    fuzz_violation(NULL, text);
}

/* CRC-8H2F (poly 0x2F, init 0xFF, final XOR 0xFF), bit by bit: not the firmware's */
static uint8_t crc8h2f(const uint8_t *p, size_t n, uint8_t data_id)
{
    uint8_t crc = 0xFFU;
    size_t i;
    unsigned k;
    for (i = 0U; i <= n; ++i) {
        crc ^= i < n ? p[i] : data_id;
        for (k = 0U; k < 8U; ++k) {
            crc = (crc & 0x80U) != 0U ? (uint8_t)((crc << 1) ^ 0x2FU) : (uint8_t)(crc << 1);
        }
    }
    return (uint8_t)(crc ^ 0xFFU);
}

/* A cycle-bound stream (hdc_e2e_p02_check_cycle): the counter is the frame's joint cycle,
 * the CRC carries the cycle's epoch; a receiver of that cycle takes it once, then the next
 * cycle's as OK. The cycle is taken from the fuzz bytes. */
static void check_cycle_bound(const message_case *c, const hdc_e2e_p02_config_t *e2e,
                              const uint8_t *frame)
{
    const uint32_t modulus = (uint32_t)HDC_E2E_P02_CYCLE_MODULUS;
    const uint32_t cycle = ((uint32_t)frame[2] | ((uint32_t)frame[3] << 8)) % modulus;
    const uint32_t next = (cycle + 1U) % modulus;
    const uint8_t fold = (uint8_t)((cycle >> 4) % (uint32_t)HDC_E2E_P02_CYCLE_EPOCHS);
    hdc_e2e_p02_rx_state_t rx;
    hdc_e2e_p02_tx_state_t tx;
    uint8_t copy[8];
    memcpy(copy, frame, c->length);
    if (hdc_e2e_p02_protect_cycle(e2e, copy, c->length, cycle) != HDC_E2E_OK
        || (copy[1] & 0x0FU) != (cycle & 0x0FU)
        || copy[0] != crc8h2f(&copy[1], c->length - 1U,
                              (uint8_t)(e2e->data_id_list[cycle & 0x0FU] ^ fold))) {
        fail(c, "a cycle-bound frame's counter and CRC are not its cycle's");
    }
    if (e2e->cycle_stamp_byte != 0U
        && ((uint32_t)copy[e2e->cycle_stamp_byte] | ((uint32_t)copy[e2e->cycle_stamp_byte + 1U] << 8))
               != cycle) {
        fail(c, "a cycle-bound frame does not carry its cycle");
    }
    (void)hdc_e2e_p02_rx_init(&rx);
    if (hdc_e2e_p02_check_cycle(e2e, &rx, copy, c->length, cycle) != HDC_E2E_INITIAL
        || hdc_e2e_p02_check_cycle(e2e, &rx, copy, c->length, cycle) != HDC_E2E_REPEATED
        || hdc_e2e_p02_protect_cycle(e2e, copy, c->length, next) != HDC_E2E_OK
        || hdc_e2e_p02_check_cycle(e2e, &rx, copy, c->length, next) != HDC_E2E_OK) {
        fail(c, "a cycle-bound receiver does not take its cycle's frame once, then the next");
    }
    (void)hdc_e2e_p02_rx_init(&rx);
    (void)hdc_e2e_p02_tx_init(&tx);
    if (hdc_e2e_p02_check_cycle(e2e, &rx, frame, c->length - 1U, cycle) != HDC_E2E_BAD_LENGTH
        || hdc_e2e_p02_protect(e2e, &tx, copy, c->length) != HDC_E2E_BAD_ARGUMENT) {
        fail(c, "a cycle-bound stream takes a wrong length or a plain counter");
    }
}

static void check_e2e(const message_case *c, const uint8_t *frame)
{
    const hdc_e2e_p02_config_t *e2e = hdc_can_e2e_config(c->frame_id);
    hdc_e2e_p02_rx_state_t rx;
    hdc_e2e_p02_tx_state_t tx;
    uint8_t crc = 0U, copy[8];
    hdc_e2e_status_t st;
    bool good;
    if (e2e == NULL || e2e->length != c->length) {
        fail(c, "no E2E configuration of the message's length");
    }
    if (e2e->cycle_bound != 0U) {
        check_cycle_bound(c, e2e, frame);
        return;
    }
    if (hdc_e2e_p02_compute_crc(e2e, frame, c->length, &crc) != HDC_E2E_OK
        || crc != crc8h2f(&frame[1], c->length - 1U, e2e->data_id_list[frame[1] & 0x0FU])) {
        fail(c, "E2E CRC is not CRC-8H2F over the frame and its data ID");
    }
    good = crc == frame[0];
    (void)hdc_e2e_p02_rx_init(&rx);
    st = hdc_e2e_p02_check(e2e, &rx, frame, c->length);
    if (st != (good ? HDC_E2E_INITIAL : HDC_E2E_WRONG_CRC)) {
        fail(c, "a fresh E2E receiver does not judge the frame by its CRC");
    }
    (void)hdc_e2e_p02_rx_init(&rx);
    if (hdc_e2e_p02_check(e2e, &rx, frame, c->length - 1U) != HDC_E2E_BAD_LENGTH) {
        fail(c, "E2E takes a frame of the wrong length");
    }
    memcpy(copy, frame, c->length);
    (void)hdc_e2e_p02_tx_init(&tx);
    tx.counter = (uint8_t)(frame[1] & 0x0FU);
    (void)hdc_e2e_p02_rx_init(&rx);
    if (hdc_e2e_p02_protect(e2e, &tx, copy, c->length) != HDC_E2E_OK
        || hdc_e2e_p02_check(e2e, &rx, copy, c->length) != HDC_E2E_INITIAL
        || hdc_e2e_p02_protect(e2e, &tx, copy, c->length) != HDC_E2E_OK
        || hdc_e2e_p02_check(e2e, &rx, copy, c->length) != HDC_E2E_OK) {
        fail(c, "E2E does not take what protect produced");
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    message_case case_at;
    const message_case *c = &case_at;
    const uint8_t *src;
    size_t n;
    any_message m, again;
    uint8_t out[8 + GUARD], mask[8 + GUARD], ones[8], tail[16];
    size_t i;
    if (size == 0U) {
        return 0;
    }
    case_at = case_of(data[0] % (unsigned)HDC_FUZZ_MESSAGE_COUNT);
    src = &data[1]; /* ends where the input ends: a read past size is an ASan report */
    n = size - 1U;
    memset(&m, 0, sizeof m);
    if ((unpack_any(c, &m, src, n) == 0) != (n >= c->length)) {
        fail(c, "unpack accepts a size other than the message's length and more");
    }
    if (n < c->length) {
        return 0;
    }
    if (!in_width_any(c, &m)) {
        fail(c, "an unpacked signal is outside its bit width");
    }
    if (n > c->length && n <= sizeof tail) { /* what comes after the length is not read */
        memcpy(tail, src, n);
        for (i = c->length; i < n; ++i) {
            tail[i] = (uint8_t)~tail[i];
        }
        memset(&again, 0, sizeof again);
        if (unpack_any(c, &again, tail, n) != 0 || memcmp(&again, &m, sizeof m) != 0) {
            fail(c, "unpack reads past the message's length");
        }
    }
    memset(ones, 0xFF, sizeof ones);
    memset(&again, 0, sizeof again);
    memset(mask, SENTINEL, sizeof mask);
    if (unpack_any(c, &again, ones, sizeof ones) != 0 || pack_any(c, mask, &again, c->length) != (int)c->length) {
        fail(c, "pack or unpack refuses all ones");
    }
    memset(out, SENTINEL, sizeof out);
    if (pack_any(c, out, &m, c->length - 1U) >= 0 || out[0] != SENTINEL) {
        fail(c, "pack writes into a buffer shorter than the message");
    }
    if (pack_any(c, out, &m, c->length) != (int)c->length) {
        fail(c, "pack refuses what unpack produced");
    }
    for (i = 0U; i < sizeof out; ++i) {
        if (i >= c->length ? out[i] != SENTINEL : out[i] != (uint8_t)(src[i] & mask[i])) {
            fail(c, i >= c->length ? "pack writes past the message's length"
                                   : "pack(unpack(x)) is not x's signal bits");
        }
    }
    memset(&again, 0, sizeof again);
    if (unpack_any(c, &again, out, c->length) != 0 || memcmp(&again, &m, sizeof m) != 0) {
        fail(c, "unpack(pack(m)) is not m");
    }
    check_e2e(c, src);
    return 0;
}
