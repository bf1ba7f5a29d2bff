/* The fuzzer's input read as a stream of fields (libFuzzer's FuzzedDataProvider, in C).
 *
 * A harness reads its choices (start state, the next operation, a frame's bytes) from the
 * front of the input; once it is used up every read gives zeros and fuzz_input_more() is
 * false, so a harness never reads past the buffer and a short input is a valid, short run.
 * Header-only (static inline): each harness is one translation unit, and the firmware's code
 * rules (tests/firmware/test_code_rules.py) see no globals here. */
#ifndef HDC_FUZZ_INPUT_H
#define HDC_FUZZ_INPUT_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

typedef struct {
    const uint8_t *data;
    size_t size;
    size_t pos;
} fuzz_input;

static inline void fuzz_input_init(fuzz_input *in, const uint8_t *data, size_t size)
{
    in->data = data;
    in->size = data != NULL ? size : 0U;
    in->pos = 0U;
}

static inline bool fuzz_input_more(const fuzz_input *in)
{
    return in->pos < in->size;
}

static inline size_t fuzz_input_left(const fuzz_input *in)
{
    return in->size - in->pos;
}

static inline uint8_t fuzz_u8(fuzz_input *in)
{
    return fuzz_input_more(in) ? in->data[in->pos++] : 0U;
}

/* little-endian, like the wire */
static inline uint16_t fuzz_u16(fuzz_input *in)
{
    const uint16_t lo = fuzz_u8(in);
    return (uint16_t)(lo | (uint16_t)((uint16_t)fuzz_u8(in) << 8));
}

static inline uint32_t fuzz_u32(fuzz_input *in)
{
    const uint32_t lo = fuzz_u16(in);
    return lo | ((uint32_t)fuzz_u16(in) << 16);
}

/* any bit pattern, NaNs and infinities included */
static inline float fuzz_f32(fuzz_input *in)
{
    const uint32_t bits = fuzz_u32(in);
    float f;
    memcpy(&f, &bits, sizeof f);
    return f;
}

/* n bytes, zeros past the end of the input */
static inline void fuzz_bytes(fuzz_input *in, uint8_t *dst, size_t n)
{
    size_t i;
    for (i = 0U; i < n; ++i) {
        dst[i] = fuzz_u8(in);
    }
}

#endif
