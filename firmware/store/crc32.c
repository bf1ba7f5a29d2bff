#include "crc32.h"

uint32_t hdc_crc32_update(uint32_t crc, const uint8_t *p, uint32_t n)
{
    uint32_t i;
    unsigned b;
    for (i = 0U; i < n; ++i) {
        crc ^= p[i];
        for (b = 0U; b < 8U; ++b) {
            crc = (crc >> 1) ^ (0xEDB88320UL & (0UL - (crc & 1UL)));
        }
    }
    return crc;
}

uint32_t hdc_crc32(const uint8_t *p, uint32_t n)
{
    return ~hdc_crc32_update(0xFFFFFFFFUL, p, n);
}
