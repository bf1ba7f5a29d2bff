"""The STM32G474 drive application as `make stm32-image` links it, once per slot (slot_a.ld,
slot_b.ld): warning-free, within a slot's payload (212,480 B, design section 1), its vector
table at the slot + 0x200 where the bootloader jumps and VTOR points, nothing loaded outside
its slot (the header area, the other slot, the reserved pages and the parameter store are
never in the image), one mutable global (the ISR-shared state)."""
from __future__ import annotations

import re
import struct
from pathlib import Path

import pytest

from .conftest import ArmBuild
from .g4_elf import ARM_CC, loaded_segments, mutable_globals, section, symbols

pytestmark = pytest.mark.skipif(ARM_CC is None, reason="arm-none-eabi-gcc is not installed "
                                "(apt-get install gcc-arm-none-eabi libnewlib-arm-none-eabi)")

SLOTS = {"a": 0x0800C000, "b": 0x08040000}
SLOT_BYTES = 0x34000
PAYLOAD_MAX = 212_480


@pytest.fixture(scope="module")
def built(arm_build: ArmBuild) -> ArmBuild:
    for s in SLOTS:
        assert (arm_build.out / f"drive_{s}.elf").is_file(), arm_build.log
    assert not [ln for ln in arm_build.log.splitlines() if "warning" in ln.lower()], arm_build.log
    return arm_build


def test_budgets_are_printed_per_slot_and_met(built: ArmBuild) -> None:
    for s, base in SLOTS.items():
        m = re.search(rf"slot {s.upper()} payload\s+0x{base + 0x200:08X}\s+{PAYLOAD_MAX}\s+(\d+)\s+(\d+)",
                      built.log)
        assert m, built.log
        used, free = int(m.group(1)), int(m.group(2))
        assert 0 < used <= PAYLOAD_MAX and used + free == PAYLOAD_MAX
    assert re.search(r"RAM\s+(\d+) of 131072 bytes", built.log)
    assert "main() frame" in built.log


@pytest.mark.parametrize("slot", sorted(SLOTS))
def test_vector_table_at_the_slot_plus_0x200(built: ArmBuild, slot: str, tmp_path: Path) -> None:
    elf = built.out / f"drive_{slot}.elf"
    sym = symbols(elf)
    table = SLOTS[slot] + 0x200
    assert sym["hdc_g4_vectors"][0] == table and table % 512 == 0    # VTOR's alignment
    assert sym["__hdc_vectors_start"][0] == table                    # what VTOR is set to
    assert sym["__hdc_slot_start"][0] == SLOTS[slot]
    words = struct.unpack("<118I", section(elf, ".vectors", tmp_path))
    assert words[0] == 0x10008000                                    # top of CCM SRAM
    assert words[1] == sym["hdc_g4_reset_handler"][0] | 1            # Thumb bit set
    assert words[2] == sym["hdc_g4_nmi_handler"][0] | 1              # the ECC-safe load's NMI
    assert words[16 + 21] == sym["hdc_g4_fdcan1_it0_handler"][0] | 1
    assert words[16 + 54] == sym["hdc_g4_tim6_handler"][0] | 1
    default = sym["hdc_g4_default_handler"][0] | 1
    reserved = {7, 8, 9, 10, 13}
    for i, w in enumerate(words[3:], start=3):
        if i in reserved:
            assert w == 0
        elif i not in (16 + 21, 16 + 54):
            assert w == default, i
    for i, w in enumerate(words[1:], start=1):
        if w:
            assert table <= w - 1 < SLOTS[slot] + SLOT_BYTES, (i, hex(w))  # code in its slot


@pytest.mark.parametrize("slot", sorted(SLOTS))
def test_nothing_is_loaded_outside_the_slot_payload(built: ArmBuild, slot: str) -> None:
    elf = built.out / f"drive_{slot}.elf"
    base = SLOTS[slot]
    segs = loaded_segments(elf)
    assert segs
    for start, size in segs:
        assert base + 0x200 <= start and start + size <= base + SLOT_BYTES, (hex(start), size)
    assert symbols(elf)["__hdc_param_store_start"][0] == 0x0807E000
    binary = (built.out / f"drive_{slot}.bin").read_bytes()
    assert 0 < len(binary) <= PAYLOAD_MAX                            # .bin starts at slot + 0x200
    assert binary[:4] == struct.pack("<I", 0x10008000)


def test_the_two_slot_images_differ_only_in_their_addresses(built: ArmBuild) -> None:
    a = (built.out / "drive_a.bin").read_bytes()
    b = (built.out / "drive_b.bin").read_bytes()
    assert len(a) == len(b) and a != b
    sa, sb = symbols(built.out / "drive_a.elf"), symbols(built.out / "drive_b.elf")
    for name in ("main", "hdc_g4_drive_port_poll", "hdc_app_uds_poll"):
        assert sb[name][0] - sa[name][0] == SLOTS["b"] - SLOTS["a"]


@pytest.mark.parametrize("slot", sorted(SLOTS))
def test_only_the_isr_state_is_a_mutable_global(built: ArmBuild, slot: str) -> None:
    assert mutable_globals(built.out / f"drive_{slot}.elf") == ["g4_isr"]
