"""Issue 12, item 2 at the drive: erased, corrupt and recovered stores are told apart in
store_state and DRIVE_STATUS, a drive whose saved set is lost (or maybe not the newest) will
not arm until someone acknowledges (CLEAR_FAULT) or restores, and nothing good is erased.
Every bit of each stored copy is flipped in turn, and the drive booted on it."""
from __future__ import annotations

from typing import Any

import pytest

import drivecore
from hil.bench.firmware_config import RunVariant, firmware_config, start_configuration
from hil.bench.in_process_drive import InProcessDrive
from hil.scenario import load_scenario
from protocol.parameter_table import load_faults, load_parameters

from .conftest import DriveHarness, _NoBus
from .requests import command, param
from .stored_set import stored_set as _stored_set

STATES = dict(next(p for p in load_parameters() if p.name == "store_state").choices)
STORE = next(f.mask for f in load_faults() if f.name == "STORE")
TAU_A, TAU_B = 123.0, 321.0          # tau_max1 of the older (A) and the newer (B) saved set


@pytest.fixture(scope="module")
def fw() -> drivecore.Firmware:
    return drivecore.load("f32")


class Medium:
    """The STM32G474's store geometry (two 2 KiB pages, 8-byte units) in RAM."""

    def __init__(self, fw: drivecore.Firmware) -> None:
        self.fw = fw
        self.rf = fw.ffi.new("hdc_ram_flash *")
        self.flash = fw.ffi.new("hdc_flash *")
        assert fw.lib.hdc_ram_flash_init(self.rf, self.flash, 2048, 2, 8)
        self.size = 4096

    def save(self, payload: bytes) -> None:
        assert self.fw.lib.hdc_store_save(self.flash, payload, len(payload)) == 0

    def image(self) -> bytes:
        return bytes(self.fw.ffi.buffer(self.rf.mem, self.size))

    def restore(self, image: bytes) -> None:
        self.fw.ffi.memmove(self.rf.mem, image, self.size)


def _copy_bits(slot: int, length: int) -> list[int]:
    """Every bit of the copy in a slot: the 16-byte header, then the payload (at byte 16)."""
    start = slot * 2048
    return list(range(start * 8, (start + 16 + length) * 8))


def _flip(image: bytes, bit: int) -> bytes:
    b = bytearray(image)
    b[bit // 8] ^= 1 << (bit % 8)
    return bytes(b)


class Booter:
    """One drive struct, booted again and again on the medium (cheap enough for every bit)."""

    def __init__(self, fw: drivecore.Firmware) -> None:
        self.fw = fw
        self.cfg = firmware_config(fw, load_scenario(), RunVariant("deadbeat"))
        self.limits = fw.ffi.new("hdc_drive_limits *")
        fw.lib.hdc_drive_default_limits(self.cfg, self.limits)
        self.drive = fw.ffi.new("hdc_drive *")

    def boot(self, m: Medium) -> Any:
        lib = self.fw.lib
        assert lib.hdc_drive_init(self.drive, self.cfg, self.limits) == lib.HDC_OK
        lib.hdc_drive_boot(self.drive, m.flash)
        return self.drive


def _report(d: Any) -> tuple[int, int, bool, int, float]:
    store_fault = bool(d.fault_bits & STORE)
    return int(d.store_origin), int(d.store_sequence), store_fault, int(d.state), \
        float(d.cfg.sliding.tau_max[0])


def test_every_bit_of_each_copy(fw: drivecore.Firmware) -> None:
    lib = fw.lib
    a, b = _stored_set(fw, TAU_A), _stored_set(fw, TAU_B)
    default_tau = float(next(p for p in load_parameters() if p.name == "tau_max1").default)
    booter = Booter(fw)
    m = Medium(fw)
    m.save(a)
    only_a = m.image()
    m.save(b)
    both = m.image()
    fault, idle = lib.HDC_DRIVE_FAULT, lib.HDC_DRIVE_IDLE

    m.restore(b"\xff" * m.size)                                  # a new drive: erased
    assert _report(booter.boot(m)) == (STATES["defaults"], 0, False, idle, default_tau)
    m.restore(both)
    assert _report(booter.boot(m)) == (STATES["loaded"], 2, False, idle, TAU_B)

    cases = [  # (image, slot flipped, what the drive must say)
        (only_a, 0, (STATES["corrupt"], 0, True, fault, default_tau)),
        (both, 1, (STATES["recovered"], 1, True, fault, TAU_A)),   # the newest is damaged
        (both, 0, (STATES["recovered"], 2, True, fault, TAU_B)),   # cannot know it was older
    ]
    for image, slot, expected in cases:
        bits = _copy_bits(slot, len(a))
        assert len(bits) == (16 + len(a)) * 8 and len(a) > 290
        for bit in bits:
            bad = _flip(image, bit)
            m.restore(bad)
            got = _report(booter.boot(m))
            assert got == expected, (slot, bit, got)
            assert m.image() == bad, (slot, bit)                 # booting erased nothing
    for bit_a, bit_b in zip(_copy_bits(0, len(a))[::61], _copy_bits(1, len(b))[::59]):
        m.restore(_flip(_flip(both, bit_a), bit_b))              # both copies bad
        assert _report(booter.boot(m)) == (STATES["corrupt"], 0, True, fault, default_tau)


def _harness(fw: drivecore.Firmware, m: Medium) -> DriveHarness:
    sc = load_scenario()
    cfg = firmware_config(fw, sc, RunVariant("deadbeat"))
    return DriveHarness(drive=InProcessDrive(_NoBus(), cfg, fw, store=m.flash),
                        q0=start_configuration(sc))


def _status(h: DriveHarness) -> Any:
    for _ in range(int(h.drive.drive.cfg.joint_ratio)):
        st = [r for r in h.cycle_frames() if r.name == "DRIVE_STATUS"]
        if st:
            return st[-1].signals
    raise AssertionError("no DRIVE_STATUS in a task period")


def _corrupt_store(fw: drivecore.Firmware) -> tuple[Medium, bytes]:
    m = Medium(fw)
    m.save(_stored_set(fw, TAU_A))
    bad = _flip(m.image(), 40 * 8 + 5)                          # one bit of the payload
    m.restore(bad)
    return m, bad


@pytest.mark.parametrize("answer", ["clear", "defaults"])
def test_a_corrupt_store_refuses_to_arm_until_answered(fw: drivecore.Firmware,
                                                       answer: str) -> None:
    lib = fw.lib
    m, bad = _corrupt_store(fw)
    h = _harness(fw, m)
    st = _status(h)
    assert st["drive_state"] == lib.HDC_DRIVE_FAULT and st["fault_bits"] & lib.HDC_FAULT_STORE
    assert param(h, "READ", lib.HDC_PARAM_STORE_STATE)["value"] == STATES["corrupt"]
    for _ in range(3):
        h.cycle_frames()                                         # fresh streams
    command(h, "ARM")
    assert h.state == lib.HDC_DRIVE_FAULT                        # refused
    if answer == "clear":
        command(h, "CLEAR_FAULT")   # the acknowledgement
        assert param(h, "READ", lib.HDC_PARAM_STORE_STATE)["value"] == STATES["corrupt"]  # still
    else:
        assert param(h, "RESTORE_DEFAULTS")["status"] == 0                       # RESTORE_DEFAULTS
    assert h.state == lib.HDC_DRIVE_IDLE
    assert _status(h)["fault_bits"] == 0
    command(h, "ARM")
    assert h.state == lib.HDC_DRIVE_ARMED
    assert m.image() == bad                                      # nothing erased


def test_a_good_save_replaces_the_damaged_copy(fw: drivecore.Firmware) -> None:
    lib = fw.lib
    m, bad = _corrupt_store(fw)
    h = _harness(fw, m)
    assert h.state == lib.HDC_DRIVE_FAULT and h.drive.drive.fault_bits == lib.HDC_FAULT_STORE
    r = param(h, "SAVE")                                         # SAVE, while in FAULT
    assert (r["status"], r["value"]) == (0, 1.0)
    assert h.state == lib.HDC_DRIVE_IDLE and not h.drive.drive.fault_bits
    again = _harness(fw, m)                                      # power cycle
    # loaded, not recovered: the damaged copy was superseded by the save and erased
    assert int(again.drive.drive.store_origin) == STATES["loaded"]
    assert again.state == lib.HDC_DRIVE_IDLE
