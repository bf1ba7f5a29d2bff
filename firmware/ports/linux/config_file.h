/* The Linux port's configuration store: an hdc_config written by the host as a file
 * (magic, size, CRC-32, then the struct), checked before use. The tuning console's parameter
 * service will replace it. */
#ifndef HDC_CONFIG_FILE_H
#define HDC_CONFIG_FILE_H

#include "hdc/config.h"

/* 0 on success; -1 with the reason on stderr (missing, wrong size, bad CRC, invalid). */
int hdc_config_file_load(const char *path, hdc_config *cfg);

#endif
