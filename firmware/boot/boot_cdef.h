/* The bootloader core's public API as cffi sees it (build/native/libhdc_boot.so): the
 * Makefile runs this through the preprocessor with empty stand-ins for the standard headers
 * (firmware/ports/cffi/cdef_include), so everything included must be plain declarations.
 * Every public header of firmware/boot is listed here; engineer B adds the UDS ones. */
#ifndef HDC_BOOT_CDEF_H
#define HDC_BOOT_CDEF_H

/* The flash medium (whole array) and the RAM medium with power cuts and ECC tears */
#include "flash.h"
#include "ram_flash.h"

/* The bootloader core */
#include "boot_ids.h"
#include "boot_map.h"
#include "boot_crypto.h"
#include "boot_keys.h"
#include "boot_image.h"
#include "boot_decide.h"
#include "boot_slots.h"
#include "boot_update.h"
#include "boot_security.h"

/* UDS on ISO-TP (engineer B) */
#include "isotp.h"
#include "uds_server.h"
#include "boot_state_did.h"
#include "boot_uds.h"
#include "app_uds.h"

#endif
