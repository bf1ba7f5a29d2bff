"""The RAM medium: exact NOR semantics and the power cut it injects (firmware/store/ram_flash.c).
The store's power-cut tests are only as good as this model, so it is pinned here."""
from __future__ import annotations

import pytest

import drivecore

from .medium import RamMedium


def _program(m: RamMedium, offset: int, data: bytes) -> int:
    buf = m.ffi.new("uint8_t[]", max(1, len(data)))
    m.ffi.memmove(buf, data, len(data))
    return int(m.flash.ops.program(m.flash.ctx, offset, buf, len(data)))


def _erase(m: RamMedium, page: int) -> int:
    return int(m.flash.ops.erase_page(m.flash.ctx, page))


def _read(m: RamMedium, offset: int, n: int) -> tuple[int, bytes]:
    buf = m.ffi.new("uint8_t[]", max(1, n))
    rc = int(m.flash.ops.read(m.flash.ctx, offset, buf, n))
    return rc, bytes(m.ffi.buffer(buf, n))


def test_init_gives_an_erased_medium_and_fills_the_flash(fw: drivecore.Firmware) -> None:
    m = RamMedium(fw, 256, 8, 8)
    assert m.image() == b"\xff" * 2048
    assert (m.flash.page_size, m.flash.page_count, m.flash.write_unit) == (256, 8, 8)
    assert m.flash.ctx == m.rf
    assert m.rf.powered and m.rf.ops_left == -1 and m.ops == 0


@pytest.mark.parametrize("geometry", [
    (8192, 2, 8),    # 16 KiB: does not fit
    (4097, 2, 1),    # 8194 bytes
    (0x80000000, 2, 8),   # page_size * page_count overflows 32 bits
    (0, 2, 8), (256, 0, 8), (256, 2, 0),
    (250, 2, 8),     # a page that is not whole write units
])
def test_init_refuses_what_does_not_fit(fw: drivecore.Firmware, geometry: tuple[int, int, int]
                                        ) -> None:
    rf = fw.ffi.new("hdc_ram_flash *")
    flash = fw.ffi.new("hdc_flash *")
    assert not fw.lib.hdc_ram_flash_init(rf, flash, *geometry)


def test_program_writes_only_erased_bytes_and_a_refusal_writes_nothing(
        fw: drivecore.Firmware) -> None:
    m = RamMedium(fw, 64, 2, 8)
    ok, not_erased = fw.lib.HDC_FLASH_OK, fw.lib.HDC_FLASH_E_NOT_ERASED
    assert _program(m, 8, b"\x12" * 8) == ok
    # the same unit again, even with a value that only clears bits: refused (STM32G4 PROGERR)
    assert _program(m, 8, b"\x00" * 8) == not_erased
    # a longer program whose LAST unit is programmed: refused as a whole, first unit unwritten
    before = m.image()
    assert _program(m, 0, b"\x34" * 16) == not_erased
    assert m.image() == before
    assert m.rf.programs == 1
    assert _erase(m, 0) == ok
    assert m.image()[:64] == b"\xff" * 64
    assert _program(m, 8, b"\x00" * 8) == ok       # after the erase it goes in


def test_erase_touches_exactly_one_page(fw: drivecore.Firmware) -> None:
    m = RamMedium(fw, 64, 4, 8)
    for off in range(0, 256, 8):
        assert _program(m, off, bytes([off // 8]) * 8) == fw.lib.HDC_FLASH_OK
    before = m.image()
    assert _erase(m, 2) == fw.lib.HDC_FLASH_OK
    after = m.image()
    assert after[:128] == before[:128] and after[192:] == before[192:]
    assert after[128:192] == b"\xff" * 64


def test_alignment_and_range_are_checked(fw: drivecore.Firmware) -> None:
    m = RamMedium(fw, 64, 2, 8)
    lib = fw.lib
    assert _program(m, 4, b"\x00" * 8) == lib.HDC_FLASH_E_ALIGN
    assert _program(m, 0, b"\x00" * 12) == lib.HDC_FLASH_E_ALIGN
    assert _program(m, 120, b"\x00" * 16) == lib.HDC_FLASH_E_RANGE
    assert _program(m, 0xFFFFFFF8, b"\x00" * 16) == lib.HDC_FLASH_E_RANGE   # offset+len wraps
    assert _erase(m, 2) == lib.HDC_FLASH_E_RANGE
    assert _read(m, 120, 9)[0] == lib.HDC_FLASH_E_RANGE
    assert _read(m, 0xFFFFFFFF, 2)[0] == lib.HDC_FLASH_E_RANGE
    assert _read(m, 120, 8) == (lib.HDC_FLASH_OK, b"\xff" * 8)
    assert m.image() == b"\xff" * 128 and m.ops == 0


def test_cut_fails_the_op_and_everything_after_until_reboot(fw: drivecore.Firmware) -> None:
    m = RamMedium(fw, 64, 2, 8)
    lib = fw.lib
    m.cut_after(2)
    assert _program(m, 4, b"\x00" * 8) == lib.HDC_FLASH_E_ALIGN   # refused: not an operation
    assert _program(m, 0, b"\x01" * 8) == lib.HDC_FLASH_OK
    assert _erase(m, 1) == lib.HDC_FLASH_OK
    before = m.image()
    assert _program(m, 8, b"\x02" * 8) == lib.HDC_FLASH_E_IO      # op 3: the cut
    assert not m.rf.powered
    assert m.image() == before                                     # no tear: nothing written
    assert _read(m, 0, 8)[0] == lib.HDC_FLASH_E_IO                 # dead: reads fail too
    assert _erase(m, 0) == lib.HDC_FLASH_E_IO
    m.reboot()
    assert _read(m, 0, 8) == (lib.HDC_FLASH_OK, b"\x01" * 8)
    assert _program(m, 8, b"\x02" * 8) == lib.HDC_FLASH_OK


def test_torn_erase_leaves_the_first_half_erased_and_the_rest_partly(
        fw: drivecore.Firmware) -> None:
    m = RamMedium(fw, 64, 2, 8)
    old = bytes(range(0x10, 0x50))
    assert _program(m, 0, old) == fw.lib.HDC_FLASH_OK
    m.cut_after(0, tear=True)
    assert _erase(m, 0) == fw.lib.HDC_FLASH_E_IO
    page = m.image()[:64]
    assert page[:32] == b"\xff" * 32
    # erasing only sets bits: each byte of the second half is old | something
    assert all(b & o == o for b, o in zip(page[32:], old[32:]))
    assert page[32:] != old[32:]            # and the model really does disturb it
    assert m.rf.erases == 1


@pytest.mark.parametrize("units", [1, 2, 3, 8])
def test_torn_program_writes_half_the_units_and_garbles_the_next(
        fw: drivecore.Firmware, units: int) -> None:
    m = RamMedium(fw, 128, 2, 8)
    data = bytes(range(1, 8 * units + 1))
    m.cut_after(0, tear=True)
    assert _program(m, 64, data) == fw.lib.HDC_FLASH_E_IO
    img = m.image()
    done = (units // 2) * 8
    assert img[64:64 + done] == data[:done]                 # whole units before the cut
    torn = img[64 + done:64 + done + 8]
    assert torn != b"\xff" * 8 and torn != data[done:done + 8]   # the unit in flight: garbage
    assert img[64 + done + 8:] == b"\xff" * (len(img) - 64 - done - 8)   # later: untouched
    assert img[:64] == b"\xff" * 64
    assert not m.rf.powered


def test_tear_is_deterministic(fw: drivecore.Firmware) -> None:
    """The same history gives the same garbage: a failing power-cut case replays exactly."""
    images = []
    for _ in range(2):
        m = RamMedium(fw, 128, 2, 8)
        m.cut_after(0, tear=True)
        _program(m, 0, b"\x00" * 32)
        images.append(m.image())
    assert images[0] == images[1]
