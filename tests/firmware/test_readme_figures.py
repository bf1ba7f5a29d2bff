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
    out = """STM32G474 drive image build/stm32g474/drive.elf:
  flash 38752 of 524288 bytes (7.4 %; the last 8192 are the parameter store, the image may use 516096)
  RAM   33100 of 131072 bytes (25.3 %): data 0 + bss 332 in SRAM1+SRAM2 (98304), stack 32768 = all of CCM SRAM
   text	   data	    bss	    dec	    hex	filename
  11262	      0	      0	  11262	   2bfe	(TOTALS)
   text	   data	    bss	    dec	    hex	filename
  29642	      4	      8	  29654	   73d6	(TOTALS)
"""
    f = _figures()
    s = f.parse_arm_sizes(out)
    assert (s.core_text, s.application_text, s.data_bss, s.flash, s.ram, s.stack) == (
        11262, 29642, 12, 38752, 33100, 32768)
    text = f.arm_text(s)
    assert "control core 11,262 B" in text and "29,642 B" in text and "12 B of data" in text
    assert "38,752 B of flash (7.4 % of 512 KiB)" in text and "33,100 B of RAM (25.3 %" in text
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
