#include "config_file.h"

#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "crc32.h" /* the store's CRC-32, as zlib.crc32 on the host */

static const char MAGIC[8] = {'H', 'D', 'C', 'C', 'F', 'G', '1', '\0'};

int hdc_config_file_load(const char *path, hdc_config *cfg)
{
    uint8_t header[16];
    uint32_t size, crc;
    hdc_status st;
    FILE *f = fopen(path, "rb");
    int extra;
    if (f == NULL) {
        fprintf(stderr, "hdc-drive: cannot open configuration '%s': write it with "
                        "hil.bench_config.write_config_file()\n", path);
        return -1;
    }
    if (fread(header, 1U, sizeof header, f) != sizeof header || memcmp(header, MAGIC, 8U) != 0) {
        fprintf(stderr, "hdc-drive: '%s' is not a drive configuration file\n", path);
        fclose(f);
        return -1;
    }
    memcpy(&size, &header[8], 4U);
    memcpy(&crc, &header[12], 4U);
    if (size != (uint32_t)sizeof *cfg) {
        fprintf(stderr, "hdc-drive: '%s' holds %lu bytes, this build's hdc_config has %lu: "
                        "rewrite it with the same firmware build\n",
                path, (unsigned long)size, (unsigned long)sizeof *cfg);
        fclose(f);
        return -1;
    }
    if (fread(cfg, 1U, sizeof *cfg, f) != sizeof *cfg) {
        fprintf(stderr, "hdc-drive: '%s' is truncated\n", path);
        fclose(f);
        return -1;
    }
    extra = fgetc(f);
    fclose(f);
    if (extra != EOF || hdc_crc32((const uint8_t *)cfg, (uint32_t)sizeof *cfg) != crc) {
        fprintf(stderr, "hdc-drive: '%s' is corrupted (CRC or length)\n", path);
        return -1;
    }
    st = hdc_config_validate(cfg);
    if (st != HDC_OK) {
        fprintf(stderr, "hdc-drive: configuration refused: %s\n", hdc_status_name(st));
        return -1;
    }
    return 0;
}
