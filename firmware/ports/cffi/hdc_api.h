/* The public C API that the Python side sees through cffi.
 *
 * The Makefile runs this header through the preprocessor (-DHDC_CDEF, standard headers
 * replaced by empty stand-ins) to produce cffi's cdef, so everything included here must be
 * plain declarations: no inline function bodies, no macros that Python needs. */
#ifndef HDC_API_H
#define HDC_API_H

/* Control core: every public header of firmware/core */
#include "hdc/trig.h"
#include "hdc/small_matrix.h"
#include "hdc/planar_2r.h"
#include "hdc/controller.h"

/* Protocol: E2E protection (profile 2) and the generated frame pack/unpack code */
#include "e2e_p02.h"
#include "hdc_can.h"
#include "hdc_can_e2e.h"

/* Drive application: states, supervision, frames in and out */
#include "hdc_params.h"
#include "hdc_trace_signals.h"
#include "param_service.h"
#include "trace.h"
#include "drive.h"
#include "drive_signals.h"

/* Parameter store: two-copy flash store and the RAM medium with power-cut injection */
#include "flash.h"
#include "param_store.h"
#include "ram_flash.h"

/* The Linux port's file-backed flash (the library is native only) */
#include "flash_file.h"

#endif
