"""Compiling the protocol C code on its own (without the control core), for the warning
checks and for a private library when the product library has not been built."""
from __future__ import annotations

import subprocess
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
PROTO = REPO / "firmware" / "protocol"
GENERATED = PROTO / "generated"
CDEF_INCLUDE = REPO / "firmware" / "ports" / "cffi" / "cdef_include"

# The Makefile's flags: the protocol code must build with exactly these.
WARN = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-Wshadow",
        "-Wstrict-prototypes", "-Wmissing-prototypes", "-Wvla", "-Wcast-qual",
        "-Wdouble-promotion", "-Wundef", "-ffp-contract=off", "-fno-math-errno"]
ARM = ["-mcpu=cortex-m4", "-mfpu=fpv4-sp-d16", "-mfloat-abi=hard", "-mthumb", "-O2"]
INCLUDES = [f"-I{PROTO}", f"-I{GENERATED}"]
HEADERS = ("e2e_p02.h", "hdc_can.h", "hdc_can_e2e.h")


def sources() -> list[Path]:
    return sorted(PROTO.glob("*.c")) + sorted(GENERATED.glob("*.c"))


def compile_objects(cc: str, flags: list[str], out: Path) -> list[str]:
    """Compile every protocol source to an object; return one report per failing or noisy
    compile (empty: all compiled without a single diagnostic)."""
    out.mkdir(parents=True, exist_ok=True)
    reports = []
    for src in sources():
        r = subprocess.run([cc, *WARN, *flags, *INCLUDES, "-c", str(src),
                            "-o", str(out / (src.stem + ".o"))], capture_output=True, text=True)
        if r.returncode != 0 or r.stderr:
            reports.append(f"{cc} {' '.join(flags)} {src.name}:\n{r.stderr}")
    return reports


def build_shared(out: Path) -> tuple[Path, str]:
    """A shared library of the protocol code and its cffi cdef (as the Makefile makes them)."""
    out.mkdir(parents=True, exist_ok=True)
    so = out / "libhdc_protocol.so"
    subprocess.run(["gcc", *WARN, "-O2", "-fPIC", "-shared", *INCLUDES,
                    *map(str, sources()), "-o", str(so), "-lm"], check=True)
    api = out / "protocol_api.h"
    api.write_text("".join(f'#include "{h}"\n' for h in HEADERS))
    cdef = subprocess.run(["gcc", "-E", "-P", "-nostdinc", f"-I{CDEF_INCLUDE}", *INCLUDES,
                           "-DHDC_CDEF=1", str(api)], check=True, capture_output=True,
                          text=True).stdout
    return so, cdef
