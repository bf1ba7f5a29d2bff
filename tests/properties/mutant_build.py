"""The firmware library built with a planted bug: one source file copied and edited, then the
library's sources compiled as the Makefile's libhdc_f32.so rule does (at -O1: quicker, and the
bug does not depend on it) and loaded through cffi with the product's declarations."""
from __future__ import annotations

import subprocess
from pathlib import Path

import cffi

import drivecore

REPO = Path(__file__).resolve().parents[2]
FIRMWARE = REPO / "firmware"
# the top-level Makefile's WARN, FPFLAGS and INCLUDES
WARN = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-Wshadow", "-Wstrict-prototypes",
        "-Wmissing-prototypes", "-Wvla", "-Wcast-qual", "-Wdouble-promotion", "-Wundef",
        "-ffp-contract=off", "-fno-math-errno"]
INCLUDES = [f"-I{FIRMWARE / d}" for d in ("core/include", "protocol", "protocol/generated", "drive",
                                          "drive/generated", "store", "ports/linux")]


def library_sources() -> list[Path]:
    """SO_SRCS of the Makefile: core, protocol, drive, store and the Linux port's flash file."""
    globs = ("core/src/*.c", "protocol/*.c", "protocol/generated/*.c", "drive/*.c",
             "drive/generated/*.c", "store/*.c")
    return [p for g in globs for p in sorted(FIRMWARE.glob(g))] + \
        [FIRMWARE / "ports" / "linux" / "flash_file.c"]


def planted(source: Path, old: str, new: str, out: Path) -> Path:
    """A copy of `source` in `out` with `old` (which must occur exactly once) replaced."""
    text = source.read_text()
    if text.count(old) != 1:
        raise AssertionError(f"{source.name} no longer holds exactly one {old!r}: update the "
                             "planted bug, or it plants nothing")
    out.mkdir(parents=True, exist_ok=True)
    copy = out / source.name
    copy.write_text(text.replace(old, new))
    return copy


def build_mutant(source: Path, old: str, new: str, out: Path) -> drivecore.Firmware:
    """libhdc_f32.so with `source` edited, loaded (float32)."""
    copy = planted(source, old, new, out / "src")
    sources = [copy if s == source else s for s in library_sources()]
    so = out / "libhdc_f32_mutant.so"
    subprocess.run(["gcc", *WARN, "-O1", "-fPIC", "-shared", *INCLUDES, *map(str, sources),
                    "-o", str(so), "-lm"], check=True, capture_output=True, text=True)
    ffi = cffi.FFI()
    ffi.cdef((drivecore.build_dir() / "hdc_f32.cdef").read_text())
    return drivecore.Firmware(ffi=ffi, lib=ffi.dlopen(str(so)), precision="f32")
