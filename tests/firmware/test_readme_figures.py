"""The README's measured figures are the commands' output (issue 15: the sizes had drifted
from what `make firmware-arm` prints): the arm-sizes region is rewritten from a fresh build
here and must not change; the one-shot speed is this machine's, so only its form is checked."""
from __future__ import annotations

import importlib.util
import shutil
import sys
from pathlib import Path

import pytest

from protocol.readme_regions import regions

REPO = Path(__file__).resolve().parents[2]


def _figures():
    spec = importlib.util.spec_from_file_location("readme_figures",
                                                  REPO / "tools" / "readme_figures.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules.setdefault("readme_figures", module)     # its dataclasses look it up there
    spec.loader.exec_module(module)
    return module


def test_the_size_parser_reads_make_firmware_arm_s_output():
    out = """STM32G474 bootloader build/stm32g474/boot.elf (boot-1.0.0+afbead6):
  region                 address     size    used    free
  bootloader total       0x08000000   49152   44176  (89.9 %)
  RAM 33100 of 131072 bytes: data 0 + bss 332, stack 32768 = all of CCM SRAM
STM32G474 drive image, slot A (build/stm32g474/drive_a.elf):
  region                 address     size    used    free
  slot A payload         0x0800C200  212480   47660  164820  (22.4 %)
  RAM 33000 of 131072 bytes: data 0 + bss 232 in SRAM1+SRAM2 (98304), stack 32768 = all of CCM SRAM
   text	   data	    bss	    dec	    hex	filename
  11262	      0	      0	  11262	   2bfe	(TOTALS)
   text	   data	    bss	    dec	    hex	filename
  29642	      4	      8	  29654	   73d6	(TOTALS)
"""
    f = _figures()
    s = f.parse_arm_sizes(out)
    assert (s.core_text, s.application_text, s.data_bss, s.flash, s.ram, s.stack, s.boot) == (
        11262, 29642, 12, 47660, 33000, 32768, 44176)     # RAM: the application's, not the bootloader's
    text = f.arm_text(s)
    assert "control core 11,262 B" in text and "29,642 B" in text and "12 B of data" in text
    assert "47,660 B of a slot's 212,480 B (22.4 %)" in text and "33,000 B of RAM (25.2 %" in text
    assert "bootloader: 44,176 B of 49,152 B (89.9 %)" in text
    with pytest.raises(ValueError, match="no size totals"):
        f.parse_arm_sizes("make: nothing to be done")


@pytest.mark.skipif(shutil.which("arm-none-eabi-gcc") is None,
                    reason="arm-none-eabi-gcc is not installed (apt-get install gcc-arm-none-eabi)")
def test_the_readme_sizes_are_what_make_firmware_arm_prints():
    f = _figures()
    have = regions((REPO / "README.md").read_text(), "README.md")[f.ARM_REGION]
    assert have == f.arm_text(f.measure_arm_sizes()), \
        "README.md's sizes drifted: run `.venv/bin/python tools/readme_figures.py`"


def test_the_readme_one_shot_figure_is_the_benchmark_s():
    f = _figures()
    have = regions((REPO / "README.md").read_text(), "README.md")[f.ONESHOT_REGION]
    assert f.ONESHOT_FORM.match(have), \
        f"write it with `.venv/bin/python tools/readme_figures.py --oneshot`: {have!r}"
