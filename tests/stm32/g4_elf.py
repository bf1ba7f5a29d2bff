"""What the arm-none-eabi binutils say about a linked STM32G474 image."""
from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

ARM_CC = shutil.which("arm-none-eabi-gcc")


def tool(name: str) -> str:
    assert ARM_CC is not None
    return ARM_CC[: -len("gcc")] + name


def symbols(elf: Path) -> dict[str, tuple[int, str]]:
    out = subprocess.run([tool("nm"), str(elf)], capture_output=True, text=True, check=True).stdout
    table = {}
    for line in out.splitlines():
        parts = line.split()
        if len(parts) == 3:
            table[parts[2]] = (int(parts[0], 16), parts[1])
    return table


def section(elf: Path, name: str, tmp: Path) -> bytes:
    out = tmp / (elf.stem + name.replace(".", "_") + ".bin")
    subprocess.run([tool("objcopy"), "-O", "binary", f"--only-section={name}", str(elf), str(out)],
                   check=True)
    return out.read_bytes()


def loaded_segments(elf: Path) -> list[tuple[int, int]]:
    """(load address, file size) of every LOAD segment with bytes in it: what gets programmed."""
    headers = subprocess.run([tool("readelf"), "-lW", str(elf)], capture_output=True, text=True,
                             check=True).stdout
    segs = []
    for line in headers.splitlines():
        f = line.split()
        if f and f[0] == "LOAD" and int(f[4], 16) > 0:
            segs.append((int(f[3], 16), int(f[4], 16)))
    return segs


def mutable_globals(elf: Path) -> list[str]:
    return sorted(name for name, (_, kind) in symbols(elf).items()
                  if kind in "bBdDcCsSgG" and not name.startswith("_"))
