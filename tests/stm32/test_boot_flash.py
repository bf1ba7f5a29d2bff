"""The bootloader's flash writes on the register-level fake of the STM32G474's flash: the
whole-array medium (bank/page math with DBANK, BKER, write windows), the ECC-safe read and
its NMI, and the slot writer of the boot core driven through the port (boot_port.c):
erase of the target's pages header page first, double-word programs, never a write outside
the target slot, WRP refusals, and the power-cut matrix of the design (3.3) replayed on the
fake: a cut (optionally tearing the operation) after every flash operation of an update."""
from __future__ import annotations

import pytest

from .g4_boot import (FLASH_BASE, NRC_OUT_OF_RANGE, NRC_PROGRAMMING_FAILURE, ROLLBACK,
                      SLOT_BASE, SLOT_BYTES, TRIAL, Boot, signed)
from .g4_fake import F_ECCR, FLASH_E_ECC, FLASH_E_RANGE, FLASH_OK, G4Fake

ECCD, ECCC, BK_ECC, SYSF_ECC = 1 << 31, 1 << 30, 1 << 21, 1 << 22
PER, BKER, STRT = 1 << 1, 1 << 11, 1 << 16
ERASE, PROGRAM = 1, 2
LOAD_PC, LOAD_END = 0x08001000, 0x08001006    # the fake's ECC-safe load (fake_g4.c)


def pnb(cr: int) -> int:
    return cr >> 3 & 0x7F


@pytest.fixture()
def bl(boot: G4Fake) -> Boot:
    b = Boot(boot)
    b.blank()
    return b


def open_window(fake: G4Fake, offset: int, size: int, w_off: int, w_size: int) -> tuple[int, int, int]:
    ps, pc = fake.ffi.new("uint32_t *"), fake.ffi.new("uint32_t *")
    st = int(fake.lib.h_flash_open_window(offset, size, w_off, w_size, 100_000, ps, pc))
    return st, int(ps[0]), int(pc[0])


# ---- the medium ------------------------------------------------------------------------

def test_the_whole_array_follows_dbank(bl: Boot) -> None:
    fake = bl.fake
    assert open_window(fake, 0, 0x80000, 0xC000, 0x68000) == (FLASH_OK, 2048, 256)
    bl.blank(dual_bank=False)
    assert open_window(fake, 0, 0x80000, 0xC000, 0x68000) == (FLASH_OK, 4096, 128)


def test_regions_and_windows_are_whole_pages_inside(bl: Boot) -> None:
    fake = bl.fake
    assert open_window(fake, 0x8000, 2048, 0x8000 - 0x8000, 2048)[0] == FLASH_OK  # one page
    assert open_window(fake, 0, 0x80000 + 2048, 0, 0)[0] == FLASH_E_RANGE
    assert open_window(fake, 0, 0x80000, 0xC000, 0x74000 + 2048)[0] == FLASH_E_RANGE  # past it
    assert open_window(fake, 0, 0x80000, 0xC100, 2048)[0] == FLASH_E_RANGE    # not a page start
    assert open_window(fake, 0, 0x80000, 0xC000, 100)[0] == FLASH_E_RANGE


def test_erase_and_program_outside_the_window_are_refused_before_the_controller(bl: Boot) -> None:
    fake = bl.fake
    bl.guard(0, 0x80000)
    assert open_window(fake, 0, 0x80000, 0xC000, 2048)[0] == FLASH_OK
    assert fake.flash_erase(3) == FLASH_E_RANGE                     # the bootloader's page 3
    assert fake.flash_erase(0x7E000 // 2048) == FLASH_E_RANGE        # the store
    assert fake.flash_erase(0xC000 // 2048 + 1) == FLASH_E_RANGE     # the window's neighbour
    assert fake.flash_program(0x7E000, b"\x00" * 8) == FLASH_E_RANGE
    assert fake.flash_program(0xC800, b"\x00" * 8) == FLASH_E_RANGE
    assert fake.flash_stat("erases") == 0 and fake.flash_stat("programs") == 0
    assert fake.flash_stat("unlocks") == 0                          # never got near FLASH_CR
    assert fake.flash_erase(0xC000 // 2048) == FLASH_OK
    assert fake.flash_program(0xC1D0, b"CONFIRMD") == FLASH_OK
    assert fake.array_read(0xC1D0, 8) == b"CONFIRMD"


@pytest.mark.parametrize("dual", [True, False])
def test_bank_and_page_numbers_of_every_slot_page(bl: Boot, dual: bool) -> None:
    """RM0440 3.3.6: PNB is the page within its bank; BKER names bank 2 (DBANK = 1 only)."""
    bl.blank(dual_bank=dual)
    bl.guard(0xC000, 0x74000)
    fake = bl.fake
    assert open_window(fake, 0, 0x80000, 0xC000, 0x68000)[0] == FLASH_OK
    page = 2048 if dual else 4096
    for offset in (0xC000, 0x3F000 + (0 if dual else -0x1000), 0x40000, 0x73000):
        fake.lib.fake_flash_clear_log()
        assert fake.flash_erase(offset // page) == FLASH_OK
        (kind, at, cr), = bl.log()
        assert (kind, at) == (ERASE, offset) and cr & PER and cr & STRT
        if dual:
            assert pnb(cr) == (offset // page) % 128 and bool(cr & BKER) == (offset >= 0x40000)
        else:
            assert pnb(cr) == offset // page and not cr & BKER
        assert fake.array_read(offset, page) == b"\xff" * page


# ---- ECC -------------------------------------------------------------------------------

def test_a_torn_double_word_reads_as_an_ecc_error_not_a_hang(bl: Boot) -> None:
    fake = bl.fake
    fake.array_write(0x40000, bytes(range(64)))
    fake.lib.fake_flash_set_torn(0x40010, 1)
    assert open_window(fake, 0, 0x80000, 0, 0)[0] == FLASH_OK          # read-only medium
    assert fake.flash_read(0x40000, 16) == (FLASH_OK, bytes(range(16)))
    assert fake.flash_read(0x40000, 32)[0] == FLASH_E_ECC
    assert fake.flash_read(0x40014, 2)[0] == FLASH_E_ECC                # either word of it
    assert fake.flash_read(0x40018, 8) == (FLASH_OK, bytes(range(0x18, 0x20)))
    assert fake.flash_stat("ecc_nmis") == 2 and fake.flash_stat("fatal_nmis") == 0
    assert fake.lib.h_flash_ecc_errors() == 2
    assert fake.lib.fake_flash_peek(F_ECCR) & ECCD == 0                # cleared by the handler


def test_a_torn_double_word_is_not_programmed_over(bl: Boot) -> None:
    fake = bl.fake
    bl.guard(0xC000, 0x74000)
    assert open_window(fake, 0, 0x80000, 0xC000, 0x68000)[0] == FLASH_OK
    fake.lib.fake_flash_set_torn(0x401C8, 1)
    assert fake.flash_program(0x401C8, b"TRIEDIMG") != FLASH_OK
    assert fake.flash_stat("programs") == 0 and fake.flash_stat("fatal_nmis") == 0


def test_an_ecc_error_in_the_bootloader_pages_stays_fatal(bl: Boot) -> None:
    fake = bl.fake
    fake.lib.fake_flash_set_torn(0x7F00, 1)
    assert open_window(fake, 0, 0x80000, 0, 0)[0] == FLASH_OK
    fake.flash_read(0x7F00, 8)
    assert fake.flash_stat("fatal_nmis") >= 1          # the part would stop at the first


def nmi(fake: G4Fake, eccr: int, pc: int) -> tuple[bool, list[int]]:
    frame = fake.ffi.new("uint32_t[8]")
    handled = bool(fake.lib.h_ecc_nmi(eccr, pc, frame))
    return handled, [int(v) for v in frame]


@pytest.mark.parametrize("eccr, pc, handled", [
    (ECCD | 0xC000, LOAD_PC + 2, True),              # slot A's first double word
    (ECCD | BK_ECC | 0x1C8, LOAD_PC + 4, True),     # bank 2 offset 0x1C8: slot B's tried mark
    (ECCD | BK_ECC | 0x3E000, LOAD_END, True),      # the store (0x7E000)
    (ECCD | 0x7F00, LOAD_PC + 2, False),            # the bootloader's own pages
    (ECCD | SYSF_ECC | 0x100, LOAD_PC + 2, False),  # ST's system flash
    (ECCC | 0xC000, LOAD_PC + 2, False),            # not a double error: another NMI source
    (0, LOAD_PC + 2, False),                        # clock security system etc.
    (ECCD | 0xC000, LOAD_PC - 2, False),            # not our load: code
    (ECCD | 0xC000, LOAD_END + 2, False),
])
def test_the_nmi_handles_only_its_own_load_in_the_slots_and_store(bl: Boot, eccr: int, pc: int,
                                                                   handled: bool) -> None:
    ok, frame = nmi(bl.fake, eccr, pc)
    assert ok == handled
    ecc_left = bl.fake.lib.fake_flash_peek(F_ECCR) & ECCD
    if handled:
        assert frame[1] == 1 and frame[0] == 0xFFFFFFFF and frame[6] == pc and ecc_left == 0
    else:
        assert frame[1] == 0 and frame[6] == pc


def test_an_nmi_on_the_load_itself_steps_over_it(bl: Boot) -> None:
    ok, frame = nmi(bl.fake, ECCD | 0xD000, LOAD_PC)
    assert ok and frame[6] == LOAD_PC + 2 and frame[1] == 1


# ---- the slot writer through the port ----------------------------------------------------

def factory_a(bl: Boot, version: str = "1.0.0") -> bytes:
    img = signed(0, version)
    bl.install(0, img, sequence=1, confirmed=True)
    return img


@pytest.mark.parametrize("dual", [True, False])
def test_an_update_of_slot_b_writes_slot_b_only(bl: Boot, dual: bool) -> None:
    bl.blank(dual_bank=dual)
    factory_a(bl)
    before = bl.fake.array_read(0, 0x80000)
    bl.start()
    assert (bl.stat("boot"), bl.stat("target"), bl.stat("protected")) == (0, 1, 0)
    bl.guard_slot(1)
    bl.fake.lib.fake_flash_clear_log()
    img = signed(1, "1.1.0", size=20_000)
    feeds = bl.lib.h_boot_watchdog_feeds()
    assert bl.download(1, img) == [0] * (3 + -(-len(img) // 2048))
    log = bl.log()
    erases = [(at, cr) for kind, at, cr in log if kind == ERASE]
    programs = [at for kind, at, _ in log if kind == PROGRAM]
    page = 2048 if dual else 4096
    base = SLOT_BASE[1] - FLASH_BASE
    assert erases[0][0] == base                                       # header page first
    assert [at for at, _ in erases] == [base + i * page for i in range(-(-len(img) // page))]
    for at, cr in erases:
        assert bool(cr & BKER) == dual                                # bank 2 (dual bank only)
        assert pnb(cr) == (at // page) % (128 if dual else 256)
    assert all(at % 8 == 0 and base <= at < base + SLOT_BYTES for at in programs)
    assert len(programs) == len(set(programs))                        # each double word once
    header = [at for at in programs if at < base + 0x200]
    assert programs.index(header[0]) > programs.index(base + 0x200)   # payload before header
    assert programs[-1] == base + 0x1C0                               # the commit is last
    assert len(header) == 192 // 8 + 1
    assert bl.fake.flash_stat("erase_outside") == bl.fake.flash_stat("program_outside") == 0
    # the IWDG (2 s) is fed between the page erases, so a whole slot's erase never outlasts it
    assert bl.lib.h_boot_watchdog_feeds() - feeds >= len(erases)
    after = bl.fake.array_read(0, 0x80000)
    assert after[:base] == before[:base]                              # bootloader, slot A
    assert after[base + SLOT_BYTES:] == before[base + SLOT_BYTES:]   # reserved, store
    assert after[base:base + len(img)][0x200:] == img[0x200:]
    bl.power_on()
    assert (bl.stat("rule"), bl.stat("boot")) == (TRIAL, 1)
    assert bl.slot(1).tried and bl.slot(1).sequence == 2


def test_an_update_of_slot_a_never_touches_slot_b(bl: Boot) -> None:
    bl.install(1, signed(1), sequence=7, confirmed=True)
    bl.start()
    assert (bl.stat("boot"), bl.stat("target")) == (1, 0)
    bl.guard_slot(0)
    assert bl.download(0, signed(0, "2.0.0"))[-1] == 0
    assert bl.fake.flash_stat("erase_outside") == bl.fake.flash_stat("program_outside") == 0
    erases = [at for kind, at, _ in bl.log() if kind == ERASE]
    assert erases[0] == SLOT_BASE[0] - FLASH_BASE
    assert all(cr & BKER == 0 for kind, _, cr in bl.log() if kind == ERASE)
    bl.power_on()
    assert (bl.stat("rule"), bl.stat("boot")) == (TRIAL, 0) and bl.slot(0).sequence == 8


def test_the_bootloader_the_store_and_the_running_slot_are_refused(bl: Boot) -> None:
    factory_a(bl)
    bl.start()
    bl.guard(0, 0x80000)
    bl.fake.lib.fake_flash_clear_log()
    assert bl.erase(0x08000000, 2048) == NRC_OUT_OF_RANGE
    assert bl.erase(0x08007800, 0x1000) == NRC_OUT_OF_RANGE          # across the boundary
    assert bl.erase(0x0807E000, 0x2000) == NRC_OUT_OF_RANGE          # the parameter store
    assert bl.erase(0x08074000, 0x2000) == NRC_OUT_OF_RANGE          # the reserved pages
    assert bl.erase(SLOT_BASE[0], 0x1000) == NRC_OUT_OF_RANGE        # the protected slot
    assert bl.log() == []


def test_the_port_cannot_write_the_bootloader_even_if_asked(bl: Boot) -> None:
    """Below the core: the port's medium has a write window of the two slots."""
    factory_a(bl)
    bl.start()
    assert (bl.stat("write_offset"), bl.stat("write_size")) == (0xC000, 0x68000)


def test_a_write_protected_page_of_the_target_fails_the_erase_with_0x72(bl: Boot) -> None:
    factory_a(bl)
    bl.start()
    bl.fake.lib.fake_flash_protect_page((SLOT_BASE[1] - FLASH_BASE) // 2048 + 1)
    assert bl.erase(SLOT_BASE[1], 0x2000) == NRC_PROGRAMMING_FAILURE
    assert bl.fake.flash_stat("wrperr") >= 1
    bl.power_on()
    assert (bl.stat("boot"), bl.stat("rule")) == (0, 0)              # A runs on, confirmed


def test_a_write_protected_header_page_fails_and_nothing_is_written(bl: Boot) -> None:
    factory_a(bl)
    bl.start()
    bl.fake.lib.fake_flash_protect_page((SLOT_BASE[1] - FLASH_BASE) // 2048)
    assert bl.download(1, signed(1, "1.1.0"))[0] == NRC_PROGRAMMING_FAILURE
    assert bl.fake.flash_stat("erases") == 0 and bl.fake.flash_stat("programs") == 0


# ---- the power-cut matrix ------------------------------------------------------------------

def update_ops(bl: Boot, img: bytes) -> int:
    """Flash operations of a whole update of slot B, counted on a dry run."""
    bl.fake.lib.fake_flash_restore()
    bl.start()
    before = bl.fake.flash_stat("ops")
    assert bl.download(1, img)[-1] == 0
    return bl.fake.flash_stat("ops") - before


def test_a_power_cut_at_every_flash_operation_leaves_a_bootable_part(bl: Boot) -> None:
    """Design 3.3: after a cut at any operation, torn or not, the next power-on boots the old
    image (A) or the new one (B), B only once its header and installed mark are complete;
    no unhandled ECC NMI on the way; and an update started again afterwards succeeds."""
    old = factory_a(bl)
    bl.guard_slot(1)
    bl.fake.lib.fake_flash_snapshot()
    img = signed(1, "1.1.0", size=2500)
    total = update_ops(bl, img)
    assert total == 2 + (len(img) - 512 + 7) // 8 + 24 + 1       # 2 erases, payload, H, I
    for n in range(total):
        for tear in (False, True):
            bl.fake.lib.fake_flash_restore()
            bl.start()
            bl.fake.lib.fake_flash_cut_after(n, int(tear))
            bl.download(1, img)
            assert bl.fake.flash_stat("dead") == 1, (n, tear)
            bl.power_on()
            assert bl.stat("boot") == 0 and bl.stat("rule") == 0, (n, tear)
            assert bl.slot(0).candidate and bl.slot(0).confirmed
            assert not bl.slot(1).candidate, (n, tear)
            assert bl.fake.flash_stat("fatal_nmis") == 0, (n, tear)
            if n % 37 == 0 or n >= total - 3:
                assert bl.download(1, img)[-1] == 0, (n, tear)      # the retry completes
                bl.power_on()
                assert (bl.stat("rule"), bl.stat("boot")) == (TRIAL, 1), (n, tear)
    assert bl.fake.array_read(SLOT_BASE[0] - FLASH_BASE + 0x200, len(old) - 0x200) == old[0x200:]


def test_a_second_cut_during_the_retry(bl: Boot) -> None:
    """The store's double fault: a torn cut, then a cut of the retry; a third update still
    succeeds, and A boots until it does."""
    factory_a(bl)
    bl.guard_slot(1)
    bl.fake.lib.fake_flash_snapshot()
    img = signed(1, "1.1.0", size=2500)
    total = update_ops(bl, img)
    for first, second in ((1, 0), (total - 1, 1), (total // 2, total - 1), (0, total - 2)):
        bl.fake.lib.fake_flash_restore()
        bl.start()
        bl.fake.lib.fake_flash_cut_after(first, 1)
        bl.download(1, img)
        bl.power_on()
        bl.fake.lib.fake_flash_cut_after(second, 1)
        bl.download(1, img)
        bl.power_on()
        assert bl.stat("boot") == 0 and bl.fake.flash_stat("fatal_nmis") == 0, (first, second)
        assert bl.download(1, img)[-1] == 0
        bl.power_on()
        assert (bl.stat("rule"), bl.stat("boot")) == (TRIAL, 1)


@pytest.mark.parametrize("tear", [False, True])
def test_a_cut_during_the_tried_mark_rolls_back_next_time(bl: Boot, tear: bool) -> None:
    """Step A of design 3.3: a cut at the trial boot's tried mark (torn, or before it). That
    power-on boots A, not a trial whose mark may be missing (boot_decide.c); the next one
    sees a torn mark as tried (rollback to A) or a mark never written as a fresh trial."""
    factory_a(bl)
    bl.guard_slot(1)
    bl.start()
    assert bl.download(1, signed(1, "1.1.0"))[-1] == 0
    bl.fake.lib.fake_flash_cut_after(0, int(tear))
    bl.power_on()                                    # the cut hits this power-on's tried write
    assert bl.fake.flash_stat("dead") == 1
    assert (bl.stat("rule"), bl.stat("boot")) == (ROLLBACK, 0)       # never a trial unmarked
    bl.power_on()
    assert bl.fake.flash_stat("fatal_nmis") == 0
    if tear:
        assert (bl.stat("rule"), bl.stat("boot")) == (ROLLBACK, 0)   # torn tried = tried
    else:
        assert (bl.stat("rule"), bl.stat("boot")) == (TRIAL, 1)      # nothing was written
