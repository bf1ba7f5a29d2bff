"""A parameter set in the drive's stored form (hdc_params_serialise), for the tests that put one
in a store: the defaults with joint 1's torque limit changed, so which set booted is visible."""
from __future__ import annotations

import drivecore


def stored_set(fw: drivecore.Firmware, tau_max1: float) -> bytes:
    cfg = fw.ffi.new("hdc_config *")
    limits = fw.ffi.new("hdc_drive_limits *")
    fw.lib.hdc_params_defaults(cfg, limits)
    cfg.sliding.tau_max[0] = tau_max1
    buf = fw.ffi.new("uint8_t[]", fw.lib.HDC_PARAMS_STORED_BYTES)
    n = fw.lib.hdc_params_serialise(cfg, limits, buf, fw.lib.HDC_PARAMS_STORED_BYTES)
    return bytes(fw.ffi.buffer(buf, n))
