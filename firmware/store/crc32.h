/* CRC-32, IEEE 802.3 (reflected, polynomial 0xEDB88320): the value zlib.crc32 gives on the
 * host. Bitwise, no table in flash or RAM: what it guards is at most a few KiB. */
#ifndef HDC_CRC32_H
#define HDC_CRC32_H

#include <stdint.h>


/* Running CRC over several pieces: start with 0xFFFFFFFF, finish with ~crc. */
uint32_t hdc_crc32_update(uint32_t crc, const uint8_t *p, uint32_t n);

/* The CRC-32 of one buffer (= zlib.crc32(bytes)). */
uint32_t hdc_crc32(const uint8_t *p, uint32_t n);

#endif
