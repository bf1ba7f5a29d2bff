"""Issue 12, item 2 at the store: a damaged copy is never taken for erased flash. Every bit of
each copy is flipped in turn; the load must say what it found (hdc_store_health) and change
nothing on the medium, and only the save that replaces a damaged copy may erase it."""
from __future__ import annotations

import pytest

import drivecore

from .medium import RamMedium, pattern, span

LEN = 298   # the drive's stored set (4 + 6 x 49 parameters) at 96ac659: 2,512 bits per copy


def _load_checked(m: RamMedium) -> tuple[int, bytes, int, int]:
    ffi, lib = m.ffi, m.lib
    buf = ffi.new("uint8_t[]", lib.HDC_STORE_MAX_PAYLOAD)
    length = ffi.new("uint32_t *")
    seq = ffi.new("uint32_t *")
    health = ffi.new("hdc_store_health *")
    st = int(lib.hdc_store_load_checked(m.flash, buf, lib.HDC_STORE_MAX_PAYLOAD, length, seq,
                                        health))
    return st, bytes(ffi.buffer(buf, length[0])), int(seq[0]), int(health[0])


def _copy_bits(m: RamMedium, slot: int) -> list[int]:
    """Bit positions (from the slot's start) of the copy's header and payload."""
    start = slot * m.slot_size
    head = range(start * 8, (start + 16) * 8)
    body = range((start + span(m.write_unit)) * 8, (start + span(m.write_unit) + LEN) * 8)
    return [*head, *body]


def _flipped(image: bytes, bit: int) -> bytes:
    b = bytearray(image)
    b[bit // 8] ^= 1 << (bit % 8)
    return bytes(b)


@pytest.fixture
def two(fw: drivecore.Firmware) -> tuple[RamMedium, bytes]:
    m = RamMedium(fw, 2048, 2, 8)             # the STM32G474's geometry
    assert m.save(pattern(LEN, 1)) == fw.lib.HDC_STORE_OK     # A, sequence 1
    assert m.save(pattern(LEN, 2)) == fw.lib.HDC_STORE_OK     # B, sequence 2
    return m, m.image()


def test_every_bit_of_the_only_copy_is_corrupt_not_empty(fw: drivecore.Firmware) -> None:
    lib = fw.lib
    m = RamMedium(fw, 2048, 2, 8)
    assert m.save(pattern(LEN, 1)) == lib.HDC_STORE_OK
    good = m.image()
    assert _load_checked(m) == (lib.HDC_STORE_OK, pattern(LEN, 1), 1, lib.HDC_STORE_HEALTH_GOOD)
    bits = _copy_bits(m, 0)
    assert len(bits) == 2512
    for bit in bits:
        bad = _flipped(good, bit)
        m.restore(bad)
        got = _load_checked(m)
        assert got == (lib.HDC_STORE_EMPTY, b"", 0, lib.HDC_STORE_HEALTH_CORRUPT), bit
        assert m.image() == bad, bit                          # the load erased nothing


@pytest.mark.parametrize("slot", [1, 0], ids=["newest", "older"])
def test_every_bit_of_one_of_two_copies_is_recovered_not_loaded(
        fw: drivecore.Firmware, two: tuple[RamMedium, bytes], slot: int) -> None:
    """The other copy is loaded, and the load says one was damaged: a damaged copy's sequence
    cannot be trusted, so it may have been the newer one (it was, for slot B)."""
    lib = fw.lib
    m, good = two
    other_seq = 1 if slot == 1 else 2
    for bit in _copy_bits(m, slot):
        bad = _flipped(good, bit)
        m.restore(bad)
        got = _load_checked(m)
        assert got == (lib.HDC_STORE_OK, pattern(LEN, other_seq), other_seq,
                       lib.HDC_STORE_HEALTH_RECOVERED), bit
        assert m.image() == bad, bit
        # the next save goes over the damaged copy: the good one is kept, and GOOD again
        good_slot = m.slot(1 - slot)
        assert m.save(b"next") == lib.HDC_STORE_OK
        assert m.slot(1 - slot) == good_slot, bit
        assert _load_checked(m) == (lib.HDC_STORE_OK, b"next", other_seq + 1,
                                    lib.HDC_STORE_HEALTH_GOOD), bit


def test_both_copies_bad_is_corrupt(fw: drivecore.Firmware, two: tuple[RamMedium, bytes]
                                    ) -> None:
    lib = fw.lib
    m, good = two
    for a, b in zip(_copy_bits(m, 0)[::97], _copy_bits(m, 1)[::89]):
        m.restore(_flipped(_flipped(good, a), b))
        assert _load_checked(m) == (lib.HDC_STORE_EMPTY, b"", 0, lib.HDC_STORE_HEALTH_CORRUPT)


def test_an_erased_medium_and_two_good_copies(fw: drivecore.Firmware,
                                              two: tuple[RamMedium, bytes]) -> None:
    lib = fw.lib
    m, _ = two
    assert _load_checked(m) == (lib.HDC_STORE_OK, pattern(LEN, 2), 2, lib.HDC_STORE_HEALTH_GOOD)
    assert _load_checked(RamMedium(fw, 2048, 2, 8)) == (lib.HDC_STORE_EMPTY, b"", 0,
                                                        lib.HDC_STORE_HEALTH_EMPTY)


@pytest.mark.parametrize("slot", [0, 1])
def test_a_failed_save_never_erases_the_damaged_copy(fw: drivecore.Firmware, slot: int) -> None:
    """All that is left of the saved set is a damaged copy (it may still be read out by hand):
    a save goes into the erased slot, so a cut at any operation keeps the damaged copy; once
    the new copy is in, the damaged one is superseded and erased."""
    lib = fw.lib
    m = RamMedium(fw, 2048, 2, 8)
    assert m.save(pattern(LEN, 1)) == lib.HDC_STORE_OK          # A
    if slot == 1:
        assert m.save(pattern(LEN, 2)) == lib.HDC_STORE_OK      # B, then A erased by hand
        m.restore(b"\xff" * m.slot_size + m.slot(1))
    bad = _flipped(m.image(), (slot * m.slot_size + 20) * 8 + 3)
    m.restore(bad)
    damaged = m.slot(slot)
    new = pattern(LEN, 7)
    before = m.ops
    assert m.save(new) == lib.HDC_STORE_OK
    ops = m.ops - before
    assert _load_checked(m) == (lib.HDC_STORE_OK, new, 1, lib.HDC_STORE_HEALTH_GOOD)
    assert m.slot(slot) == b"\xff" * m.slot_size                 # superseded, then erased
    for n in range(ops):
        for tear in (False, True):
            m.restore(bad)
            m.cut_after(n, tear)
            st = m.save(new)
            m.reboot()
            where = f"cut after {n}/{ops}, tear={tear}"
            got = _load_checked(m)
            if got[0] == lib.HDC_STORE_OK:                       # the new copy made it
                assert got[1:3] == (new, 1), where
            else:
                assert st != lib.HDC_STORE_OK, where
                assert m.slot(slot) == damaged, where            # still there, untouched
                assert got == (lib.HDC_STORE_EMPTY, b"", 0, lib.HDC_STORE_HEALTH_CORRUPT), where


def test_a_save_cut_before_its_header_is_not_damage(fw: drivecore.Firmware,
                                                    two: tuple[RamMedium, bytes]) -> None:
    """A power cut that leaves the target slot's header erased (the erase, the payload) is an
    unfinished save, not a damaged copy: the old set is GOOD. Only a torn header program (the
    last op) leaves a header that is neither erased nor valid."""
    lib = fw.lib
    m, good = two
    new = pattern(LEN, 9)
    m.restore(good)
    before = m.ops
    assert m.save(new) == lib.HDC_STORE_OK
    ops = m.ops - before
    for n in range(ops):
        for tear in (False, True):
            m.restore(good)
            m.cut_after(n, tear)
            m.save(new)
            m.reboot()
            got = _load_checked(m)
            torn_header = tear and n == ops - 1
            health = lib.HDC_STORE_HEALTH_RECOVERED if torn_header else lib.HDC_STORE_HEALTH_GOOD
            assert got == (lib.HDC_STORE_OK, pattern(LEN, 2), 2, health), (n, tear)


def test_flash_the_store_never_wrote_is_no_copy(fw: drivecore.Firmware) -> None:
    """A new board's unprogrammed pages (the STM32 fake starts at 0x5A) hold no copy: EMPTY,
    as erased flash. A header that still has the magic within a few bits is a copy gone bad."""
    lib = fw.lib
    m = RamMedium(fw, 2048, 2, 8)
    m.restore(b"\x5a" * m.size)
    assert _load_checked(m) == (lib.HDC_STORE_EMPTY, b"", 0, lib.HDC_STORE_HEALTH_EMPTY)
    m.restore(b"\xff" * m.size)
    assert m.save(pattern(LEN, 1)) == lib.HDC_STORE_OK
    good = m.image()
    for bits in ([0, 9], [1, 12, 23, 30]):                       # two and four magic bits
        bad = good
        for b in bits:
            bad = _flipped(bad, b)
        m.restore(bad)
        assert _load_checked(m)[3] == lib.HDC_STORE_HEALTH_CORRUPT, bits
