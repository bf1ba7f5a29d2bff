/* Parameter ids and values chosen from the fuzz input, weighted towards the table
 * (protocol/parameters.toml -> hdc_params.h): a random float lands inside a descriptor's
 * range rarely, and a write that is refused tells little about the checks behind it. So most
 * choices are a descriptor's min, max, default, a point between, or just outside; some are
 * any id and any bit pattern (NaN and infinities included). */
#ifndef HDC_FUZZ_PARAM_CHOICE_H
#define HDC_FUZZ_PARAM_CHOICE_H

#include <math.h>
#include <stdint.h>

#include "fuzz_input.h"
#include "hdc_params.h"

static inline uint8_t fuzz_param_id(fuzz_input *in)
{
    const uint8_t sel = fuzz_u8(in);
    if (sel < 224U) {
        const hdc_param_info *info = hdc_param_info_at((unsigned)sel % (unsigned)HDC_PARAM_COUNT);
        return info != NULL ? (uint8_t)info->id : 0U;
    }
    return fuzz_u8(in); /* any id on the wire, unknown ones included */
}

static inline float fuzz_param_value(fuzz_input *in, uint8_t id)
{
    const hdc_param_info *info = hdc_param_find(id);
    const uint8_t sel = fuzz_u8(in);
    float v;
    if (info == NULL || sel >= 0xE0U) {
        return fuzz_f32(in);
    }
    switch (sel % 8U) {
    case 0U:
        return info->min;
    case 1U:
        return info->max;
    case 2U:
        return info->def;
    case 3U: /* inside the range, whole for the integer types */
        v = info->min + (info->max - info->min) * ((float)fuzz_u16(in) / 65535.0f);
        return info->type == (uint8_t)HDC_PARAM_TYPE_F32 ? v : floorf(v);
    case 4U:
        return nextafterf(info->min, -INFINITY);
    case 5U:
        return nextafterf(info->max, INFINITY);
    case 6U: /* near the default */
        return info->def + (float)(int8_t)fuzz_u8(in) * 0.01f * (fabsf(info->def) + 1.0f);
    default:
        return (float)(int8_t)fuzz_u8(in);
    }
}

#endif
