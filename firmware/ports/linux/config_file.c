#include "config_file.h"

#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "crc32.h" /* the store's CRC-32, as zlib.crc32 on the host */

/* The header's fields are little-endian (struct.pack("<II") in hil/bench/firmware_config.py). */
static uint32_t header_u32le(const uint8_t *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}

int hdc_config_file_load(const char *path, hdc_config *cfg)
{
    /* "HDCCFG1\0", as hil/bench/firmware_config.py writes it */
    static const uint8_t MAGIC[8] = {0x48U, 0x44U, 0x43U, 0x43U, 0x46U, 0x47U, 0x31U, 0x00U};
    uint8_t header[16];
    uint32_t size;
    uint32_t crc;
    hdc_status st;
    FILE *f = fopen(path, "rb");
    int extra;
    if (f == NULL) {
        (void)fprintf(stderr, "hdc-drive: cannot open configuration '%s': write it with "
                        "hil.bench_config.write_config_file()\n", path);
        return -1;
    }
    if ((fread(header, 1U, sizeof(header), f) != sizeof(header))
        || (memcmp(header, MAGIC, 8U) != 0)) {
        (void)fprintf(stderr, "hdc-drive: '%s' is not a drive configuration file\n", path);
        (void)fclose(f);
        return -1;
    }
    size = header_u32le(&header[8]);
    crc = header_u32le(&header[12]);
    if (size != (uint32_t)sizeof(*cfg)) {
        (void)fprintf(stderr, "hdc-drive: '%s' holds %lu bytes, this build's hdc_config has %lu: "
                        "rewrite it with the same firmware build\n",
                path, (unsigned long)size, (unsigned long)sizeof(*cfg));
        (void)fclose(f);
        return -1;
    }
    if (fread(cfg, 1U, sizeof(*cfg), f) != sizeof(*cfg)) {
        (void)fprintf(stderr, "hdc-drive: '%s' is truncated\n", path);
        (void)fclose(f);
        return -1;
    }
    extra = fgetc(f);
    (void)fclose(f);
    if ((extra != EOF) || (hdc_crc32((const uint8_t *)cfg, (uint32_t)sizeof(*cfg)) != crc)) {
        (void)fprintf(stderr, "hdc-drive: '%s' is corrupted (CRC or length)\n", path);
        return -1;
    }
    st = hdc_config_validate(cfg);
    if (st != HDC_OK) {
        (void)fprintf(stderr, "hdc-drive: configuration refused: %s\n", hdc_status_name(st));
        return -1;
    }
    return 0;
}
