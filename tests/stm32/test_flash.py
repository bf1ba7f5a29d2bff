"""Flash backend of the parameter store (firmware/ports/stm32g474/g4_flash.c) through the
hdc_flash interface, against the register-and-memory fake of the flash interface: geometry
from OPTR.DBANK, unlock, page erase (PER/PNB/BKER), double-word programming, error flags."""
from __future__ import annotations

import os

from .g4_fake import (F_CR, F_SR, FLASH_E_ALIGN, FLASH_E_IO, FLASH_E_NOT_ERASED, FLASH_E_RANGE,
                      FLASH_OK, G4Fake)

LOCK, PG, PER = 1 << 31, 1 << 0, 1 << 1
WRPERR, PGSERR = 1 << 4, 1 << 7
SR_ERRORS = 0xC3FA
REGION_PAGE0_DUAL = 0x7E000 // 2048        # 252: bank 2, page 124


def opened(flash: G4Fake) -> tuple[int, int]:
    st, page_size, page_count, write_unit = flash.flash_open()
    assert st == FLASH_OK and write_unit == 8
    return page_size, page_count


def assert_idle_and_locked(flash: G4Fake) -> None:
    cr = flash.lib.fake_flash_peek(F_CR)
    assert cr & LOCK and cr & (PG | PER) == 0
    assert flash.lib.fake_flash_peek(F_SR) & SR_ERRORS == 0


def test_geometry_follows_dbank(flash: G4Fake) -> None:
    assert opened(flash) == (2048, 4)
    flash.flash_reset(dual_bank=False)
    assert opened(flash) == (4096, 2)


def test_open_rejects_regions_that_are_not_whole_pages(flash: G4Fake) -> None:
    assert flash.flash_open(offset=0x7E800, size=0x2000)[0] == FLASH_E_RANGE  # beyond 512 KiB
    assert flash.flash_open(offset=0x7E000, size=0x1000 + 8)[0] == FLASH_E_RANGE
    assert flash.flash_open(offset=0x7E000, size=2048)[0] == FLASH_E_RANGE   # one page: no 2 copies
    assert flash.flash_open(offset=0x7E100, size=0x1000)[0] == FLASH_E_RANGE
    assert flash.flash_open(size=0)[0] == FLASH_E_RANGE


def test_erase_sets_exactly_that_page_to_ff(flash: G4Fake) -> None:
    opened(flash)
    before = flash.flash_bytes(0, 0x2000)
    assert flash.flash_erase(1) == FLASH_OK
    after = flash.flash_bytes(0, 0x2000)
    assert after[2048:4096] == b"\xff" * 2048
    assert after[:2048] == before[:2048] and after[4096:] == before[4096:]
    assert flash.flash_stat("erases") == 1 and flash.flash_stat("erase_outside") == 0
    assert flash.flash_stat("pgserr") == 0 and flash.flash_stat("unlocks") == 1
    assert flash.flash_stat("cache_resets") == 1 and flash.flash_stat("cache_reset_misuse") == 0
    assert flash.flash_stat("writes_while_busy") == 0
    assert_idle_and_locked(flash)


def test_erase_in_single_bank_mode_uses_4k_pages(flash: G4Fake) -> None:
    flash.flash_reset(dual_bank=False)
    opened(flash)
    assert flash.flash_erase(1) == FLASH_OK
    assert flash.flash_bytes(4096, 4096) == b"\xff" * 4096
    assert flash.flash_bytes(0, 16) != b"\xff" * 16
    assert flash.flash_stat("erase_outside") == 0


def test_program_double_words_and_read_back(flash: G4Fake) -> None:
    opened(flash)
    assert flash.flash_erase(0) == FLASH_OK
    data = bytes(range(1, 25))
    assert flash.flash_program(8, data) == FLASH_OK
    assert flash.flash_bytes(0, 40) == b"\xff" * 8 + data + b"\xff" * 8
    assert flash.flash_read(8, 24) == (FLASH_OK, data)
    assert flash.flash_read(9, 3) == (FLASH_OK, data[1:4])          # unaligned reads are fine
    assert flash.flash_stat("programs") == 3
    assert flash.flash_stat("pgaerr") == 0 and flash.flash_stat("pgserr") == 0
    assert flash.flash_stat("progerr") == 0
    assert_idle_and_locked(flash)


def test_program_refuses_bytes_that_are_not_erased(flash: G4Fake) -> None:
    opened(flash)                          # the fake starts every page at 0x5A
    assert flash.flash_program(0, b"\x00" * 8) == FLASH_E_NOT_ERASED
    assert flash.flash_erase(0) == FLASH_OK
    assert flash.flash_program(0, b"\x11" * 8) == FLASH_OK
    assert flash.flash_program(0, b"\x11" * 8) == FLASH_E_NOT_ERASED   # twice: not again
    assert flash.flash_stat("programs") == 1 and flash.flash_stat("progerr") == 0


def test_program_alignment_and_range(flash: G4Fake) -> None:
    opened(flash)
    assert flash.flash_erase(0) == FLASH_OK
    assert flash.flash_program(4, b"\x00" * 8) == FLASH_E_ALIGN
    assert flash.flash_program(0, b"\x00" * 12) == FLASH_E_ALIGN
    assert flash.flash_program(0x2000 - 8, b"\x00" * 16) == FLASH_E_RANGE
    assert flash.flash_read(0x2000 - 4, 8)[0] == FLASH_E_RANGE
    assert flash.flash_erase(4) == FLASH_E_RANGE
    assert flash.flash_stat("programs") == 0


def test_write_protected_page_fails_with_flags_cleared(flash: G4Fake) -> None:
    opened(flash)
    assert flash.flash_erase(2) == FLASH_OK
    flash.lib.fake_flash_protect_page(REGION_PAGE0_DUAL + 2)
    assert flash.flash_erase(2) == FLASH_E_IO
    assert flash.lib.h_flash_last_error_flags() & WRPERR
    assert flash.flash_program(2 * 2048, b"\x00" * 8) == FLASH_E_IO
    assert flash.flash_stat("wrperr") == 2
    assert_idle_and_locked(flash)
    assert flash.flash_erase(3) == FLASH_OK                  # the next operation works


def test_a_stale_error_flag_is_cleared_first(flash: G4Fake) -> None:
    opened(flash)
    flash.lib.fake_flash_poke_sr(PGSERR)      # left by a previous run or the debugger
    assert flash.flash_erase(0) == FLASH_OK
    assert flash.flash_stat("erases") == 1


def test_a_flash_that_stays_busy_times_out(flash: G4Fake) -> None:
    assert flash.flash_open(polls=1000)[0] == FLASH_OK
    flash.lib.fake_flash_set_stuck_busy(1)
    assert flash.flash_erase(0) == FLASH_E_IO
    assert flash.flash_stat("erases") == 0


def test_a_whole_store_image_round_trips(flash: G4Fake) -> None:
    page_size, page_count = opened(flash)
    for page in range(page_count):
        assert flash.flash_erase(page) == FLASH_OK
    flash.lib.fake_flash_set_busy_reads(20)
    image = os.urandom(page_size * page_count)
    assert flash.flash_program(0, image) == FLASH_OK
    assert flash.flash_read(0, len(image)) == (FLASH_OK, image)
    assert flash.flash_stat("programs") == len(image) // 8
    assert flash.flash_stat("writes_while_busy") == 0        # BSY waited for every double word
