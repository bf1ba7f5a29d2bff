#include "crc32.h"

uint32_t hdc_crc32_update(uint32_t crc, const uint8_t *p, uint32_t n)
{
    uint32_t c = crc;
    uint32_t i;
    unsigned b;
    for (i = 0U; i < n; ++i) {
        c ^= p[i];
        for (b = 0U; b < 8U; ++b) {
            c = (c >> 1) ^ (0xEDB88320U & (0U - (c & 1U)));
        }
    }
    return c;
}

uint32_t hdc_crc32(const uint8_t *p, uint32_t n)
{
    return ~hdc_crc32_update(0xFFFFFFFFUL, p, n);
}
