/* The drive's parameters: checks, writes, defaults and the stored form, over the generated
 * table (protocol/parameters.toml -> hdc_params.h). The drive's CAN handler (drive.c) decides
 * what the state allows; this module decides whether a value is acceptable and applies it.
 *
 * A write is all or nothing: the value is type- and range-checked against its descriptor,
 * put into a copy of the configuration, the derived gains are re-derived, and the whole copy
 * must pass hdc_params_validate() (the core's rules and the drive's); only then is it
 * committed. A refusal names its reason (the PARAM_RESPONSE status) and changes nothing. */
#ifndef HDC_PARAM_SERVICE_H
#define HDC_PARAM_SERVICE_H

#include <stdint.h>

#include "drive_limits.h"
#include "hdc/config.h"
#include "hdc/status.h"
#include "hdc_params.h"

/* PARAM_RESPONSE.status values (protocol/hdc.dbc) */
typedef enum {
    HDC_PARAM_OK = 0,
    HDC_PARAM_E_UNKNOWN = 1,    /* no parameter with this id */
    HDC_PARAM_E_READ_ONLY = 2,
    HDC_PARAM_E_RANGE = 3,      /* outside the descriptor's [min, max] */
    HDC_PARAM_E_STATE = 4,      /* not writable in this drive state (locked while armed/running) */
    HDC_PARAM_E_STORAGE = 5,    /* the store failed, or the drive has none */
    HDC_PARAM_E_OP = 6,         /* unknown operation */
    HDC_PARAM_E_VALUE = 7,      /* not a value of the type (NaN, a fraction for an integer) */
    HDC_PARAM_E_CONFIG = 8      /* the value is in range but the whole set is invalid */
} hdc_param_result;

/* Where the drive's running set came from (the store_state read-only parameter). REJECTED,
 * CORRUPT and RECOVERED latch the STORE fault at boot: the saved set is not what runs, or may
 * not be. */
typedef enum {
    HDC_STORE_ORIGIN_DEFAULTS = 0,  /* the store is erased (or defaults were restored) */
    HDC_STORE_ORIGIN_LOADED = 1,
    HDC_STORE_ORIGIN_SAVED = 2,
    HDC_STORE_ORIGIN_REJECTED = 3,  /* a valid copy this firmware refuses, or unreadable: defaults */
    HDC_STORE_ORIGIN_NO_STORE = 4,
    HDC_STORE_ORIGIN_CORRUPT = 5,   /* no valid copy, a damaged one: defaults */
    HDC_STORE_ORIGIN_RECOVERED = 6  /* a valid copy loaded, the other damaged (maybe newer) */
} hdc_store_origin;

/* The stored form: table id u16, count u16, then count x (id u16, value float32), little
 * endian. 6 bytes per parameter. */
enum { HDC_PARAMS_STORED_BYTES = 4 + (6 * HDC_PARAM_COUNT) };

/* Type and range of one value against its descriptor. */
hdc_param_result hdc_param_check_value(const hdc_param_info *info, float value);

/* The core's configuration rules plus the drive's: a 2-joint arm (the frame set), joint_ratio
 * dividing the SYNC cycle modulus, torque limits within the TORQUE_CMD range. */
hdc_status hdc_params_validate(const hdc_config *cfg, const hdc_drive_limits *limits);

/* The table's defaults over the core's paper defaults, gains derived. */
void hdc_params_defaults(hdc_config *cfg, hdc_drive_limits *limits);

/* Check and apply one write (see above). On HDC_PARAM_E_CONFIG, *why says which rule. */
hdc_param_result hdc_params_write(hdc_config *cfg, hdc_drive_limits *limits, uint16_t id,
                                  float value, hdc_status *why);

/* The stored form of the set into buf; its length, or 0 if cap is too small. */
uint32_t hdc_params_serialise(const hdc_config *cfg, const hdc_drive_limits *limits,
                              uint8_t *buf, uint32_t cap);

/* A stored set over the defaults: each known id is checked like a write (unknown ids, from
 * another firmware, are skipped and counted); the result must validate as a whole. On any
 * refusal cfg and limits are left as they were. */
hdc_param_result hdc_params_deserialise(const uint8_t *buf, uint32_t len, hdc_config *cfg,
                                        hdc_drive_limits *limits, uint16_t *skipped,
                                        hdc_status *why);

#endif
