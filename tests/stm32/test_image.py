"""The STM32G474 drive image as `make stm32-image` links it: warning-free, within the part's
budgets, vector table where the core and RM0440 expect it, parameter store left out of the
image, one mutable global (the ISR-shared state)."""
from __future__ import annotations

import re
import shutil
import struct
import subprocess
from pathlib import Path

import pytest

from .g4_fake import REPO

ARM_CC = shutil.which("arm-none-eabi-gcc")
pytestmark = pytest.mark.skipif(ARM_CC is None, reason="arm-none-eabi-gcc is not installed "
                                "(apt-get install gcc-arm-none-eabi libnewlib-arm-none-eabi)")


def tool(name: str) -> str:
    assert ARM_CC is not None
    return ARM_CC[: -len("gcc")] + name


@pytest.fixture(scope="module")
def built(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, str]:
    build = tmp_path_factory.mktemp("g4build")
    proc = subprocess.run(["make", f"BUILD={build}", "stm32-image"], cwd=REPO,
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "warning" not in (proc.stdout + proc.stderr).lower()
    return build / "stm32g474" / "drive.elf", proc.stdout


def symbols(elf: Path) -> dict[str, tuple[int, str]]:
    out = subprocess.run([tool("nm"), str(elf)], capture_output=True, text=True, check=True).stdout
    table = {}
    for line in out.splitlines():
        parts = line.split()
        if len(parts) == 3:
            table[parts[2]] = (int(parts[0], 16), parts[1])
    return table


def section(elf: Path, name: str, tmp: Path) -> bytes:
    out = tmp / (name.strip(".") + ".bin")
    subprocess.run([tool("objcopy"), "-O", "binary", f"--only-section={name}", str(elf), str(out)],
                   check=True)
    return out.read_bytes()


def test_budgets_are_printed_and_met(built: tuple[Path, str]) -> None:
    _, log = built
    flash = re.search(r"flash (\d+) of 524288 bytes", log)
    ram = re.search(r"RAM\s+(\d+) of 131072 bytes", log)
    assert flash and ram, log
    assert 0 < int(flash.group(1)) <= 516096
    assert 0 < int(ram.group(1)) <= 131072
    assert "main() frame" in log


def test_vector_table(built: tuple[Path, str], tmp_path: Path) -> None:
    elf, _ = built
    sym = symbols(elf)
    assert sym["hdc_g4_vectors"][0] == 0x08000000
    words = struct.unpack("<118I", section(elf, ".vectors", tmp_path))
    assert words[0] == 0x10008000                       # top of CCM SRAM
    assert words[1] == sym["hdc_g4_reset_handler"][0] | 1   # Thumb bit set
    assert words[16 + 21] == sym["hdc_g4_fdcan1_it0_handler"][0] | 1
    assert words[16 + 54] == sym["hdc_g4_tim6_handler"][0] | 1
    default = sym["hdc_g4_default_handler"][0] | 1
    reserved = {7, 8, 9, 10, 13}
    for i, w in enumerate(words[2:], start=2):
        if i in reserved:
            assert w == 0
        elif i not in (16 + 21, 16 + 54):
            assert w == default, i


def test_parameter_store_is_not_in_the_image(built: tuple[Path, str]) -> None:
    elf, _ = built
    sym = symbols(elf)
    assert sym["__hdc_param_store_start"][0] == 0x0807E000
    headers = subprocess.run([tool("readelf"), "-lW", str(elf)], capture_output=True, text=True,
                             check=True).stdout
    for line in headers.splitlines():
        f = line.split()
        if f and f[0] == "LOAD" and int(f[4], 16) > 0:      # file size > 0: programmed
            start = int(f[3], 16)                            # physical (load) address
            assert start + int(f[4], 16) <= 0x0807E000 or start >= 0x08080000, line
    bin_size = (elf.parent / "drive.bin").stat().st_size
    assert bin_size < 0x7E000                               # .bin starts at 0x08000000
    assert (elf.parent / "drive.hex").read_text().startswith(":")


def test_only_the_isr_state_is_a_mutable_global(built: tuple[Path, str]) -> None:
    elf, _ = built
    mutable = sorted(name for name, (_, kind) in symbols(elf).items()
                     if kind in "bBdDcCsSgG" and not name.startswith("__hdc_")
                     and not name.startswith("_"))
    assert mutable == ["g4_isr"], mutable
