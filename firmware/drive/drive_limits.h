/* The drive's supervision limits: how long each stream may be missing before a fault. Its own
 * header because the generated parameter table (hdc_params.h) writes these fields too. */
#ifndef HDC_DRIVE_LIMITS_H
#define HDC_DRIVE_LIMITS_H

#include <stdint.h>

typedef struct {
    uint16_t meas_hold_max;       /* cycles a missing joint measurement is bridged */
    uint16_t force_max_age;       /* cycles since the last usable force frame, while running */
    uint16_t setpoint_max_age;    /* cycles since the last usable set-point, while running */
    uint16_t sync_timeout_cycles; /* joint periods without SYNC before SYNC_LOST (port-timed) */
} hdc_drive_limits;

#endif
