"""The firmware's portable C code (control core and protocol), loaded natively with cffi.

The same C sources build twice: float32 (the target's number type) and double (a reference).
`make native` builds both libraries and their cffi declarations under build/native/.
"""
from __future__ import annotations

import os
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any, Literal

import cffi

Precision = Literal["f32", "f64"]

_REPO = Path(__file__).resolve().parents[4]


def build_dir() -> Path:
    """Where `make native` puts the libraries; HDC_NATIVE_DIR overrides it."""
    return Path(os.environ.get("HDC_NATIVE_DIR", _REPO / "build" / "native"))


@dataclass(frozen=True)
class Firmware:
    """One loaded build of the firmware library."""

    ffi: cffi.FFI
    lib: Any
    precision: Precision

    @property
    def real(self) -> str:
        return "float" if self.precision == "f32" else "double"


@lru_cache(maxsize=None)
def load(precision: Precision = "f32") -> Firmware:
    """Load the native firmware library of the given precision (f32 target type, f64 reference)."""
    if precision not in ("f32", "f64"):
        raise ValueError(f"precision must be 'f32' or 'f64', not {precision!r}")
    d = build_dir()
    so = d / f"libhdc_{precision}.so"
    cdef = d / f"hdc_{precision}.cdef"
    if not so.exists() or not cdef.exists():
        raise FileNotFoundError(
            f"{so.name} or {cdef.name} is missing in {d}: run `make native` at the repository root"
        )
    ffi = cffi.FFI()
    ffi.cdef(cdef.read_text())
    lib = ffi.dlopen(str(so))
    return Firmware(ffi=ffi, lib=lib, precision=precision)
