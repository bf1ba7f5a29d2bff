"""The two-copy store (firmware/store/param_store.c) without power cuts: format, slot
alternation, sequence arithmetic, corruption, bounds."""
from __future__ import annotations

import struct
from typing import Any

import pytest

import drivecore

from .medium import MAGIC, Copy, RamMedium, encode_copy, load, pattern, save, span


def test_erased_medium_is_empty(fw: drivecore.Firmware) -> None:
    m = RamMedium(fw)
    st, data, seq = m.load()
    assert (st, data, seq) == (fw.lib.HDC_STORE_EMPTY, b"", 0)


def test_garbage_medium_is_empty_and_a_save_recovers_it(fw: drivecore.Firmware) -> None:
    m = RamMedium(fw, 256, 4, 8)
    m.restore(bytes((i * 37 + 11) & 0xFF for i in range(m.size)))
    assert m.load()[0] == fw.lib.HDC_STORE_EMPTY
    assert m.save(b"fresh") == fw.lib.HDC_STORE_OK      # the save erases before programming
    assert m.load() == (fw.lib.HDC_STORE_OK, b"fresh", 1)


def test_format_is_the_documented_one(fw: drivecore.Firmware) -> None:
    """Header {magic, sequence, length, CRC-32 (zlib's) of fields+payload} little-endian, padded
    to write units, payload padded with 0xFF; the rest of the slot stays erased."""
    m = RamMedium(fw, 256, 4, 8)
    payload = pattern(37, 1)
    assert m.save(payload) == fw.lib.HDC_STORE_OK
    expected = encode_copy(1, payload, 8)
    assert m.slot(0) == expected + b"\xff" * (m.slot_size - len(expected))
    assert m.slot(1) == b"\xff" * m.slot_size
    assert struct.unpack_from("<I", m.slot(0))[0] == MAGIC


@pytest.mark.parametrize("geometry", [(256, 4, 8), (64, 16, 32), (128, 2, 1), (2048, 2, 64),
                                      (96, 6, 24)])
def test_slots_alternate_and_the_sequence_counts_up(fw: drivecore.Firmware,
                                                    geometry: tuple[int, int, int]) -> None:
    m = RamMedium(fw, *geometry)
    limit = min(fw.lib.HDC_STORE_MAX_PAYLOAD, m.slot_size - span(m.write_unit))
    previous: Copy | None = None
    for k in range(1, 8):
        payload = pattern((k * 53) % (limit + 1), k)
        assert m.save(payload) == fw.lib.HDC_STORE_OK
        assert m.load() == (fw.lib.HDC_STORE_OK, payload, k)
        copies = m.copies()
        newest = (k - 1) % 2                       # A, B, A, ...
        assert copies[newest] == Copy(k, payload)
        assert copies[1 - newest] == previous       # the other slot keeps the previous set
        previous = copies[newest]


def test_every_length_round_trips(fw: drivecore.Firmware) -> None:
    """Lengths around the chunk (64) and write-unit (8) edges, zero and the maximum."""
    m = RamMedium(fw, 2048, 2, 8)
    for n in [0, 1, 7, 8, 9, 15, 16, 17, 63, 64, 65, 127, 128, 129, 1023, 1024]:
        payload = pattern(n, n)
        assert m.save(payload) == fw.lib.HDC_STORE_OK
        st, data, _ = m.load()
        assert (st, data) == (fw.lib.HDC_STORE_OK, payload)


def _two_copies(m: RamMedium, seq_a: int, seq_b: int) -> tuple[bytes, bytes]:
    a, b = b"copy in A", b"copy in B"
    img = bytearray(m.image())
    ca, cb = encode_copy(seq_a, a, m.write_unit), encode_copy(seq_b, b, m.write_unit)
    img[:len(ca)] = ca
    img[m.slot_size:m.slot_size + len(cb)] = cb
    m.restore(bytes(img))
    return a, b


@pytest.mark.parametrize("seq_a,seq_b,newer", [
    (1, 2, "B"), (2, 1, "A"),
    (0xFFFFFFFF, 0, "B"),             # 0 follows 0xFFFFFFFF: a plain > picks A
    (0xFFFFFFFE, 0xFFFFFFFF, "B"),
    (0x7FFFFFFF, 0x80000000, "B"),     # a signed compare of the raw values picks A
    (0x80000000, 0x7FFFFFFF, "A"),
])
def test_sequence_comparison_is_wrap_safe(fw: drivecore.Firmware, seq_a: int, seq_b: int,
                                          newer: str) -> None:
    m = RamMedium(fw, 256, 4, 8)
    a, b = _two_copies(m, seq_a, seq_b)
    st, data, seq = m.load()
    assert st == fw.lib.HDC_STORE_OK
    assert (data, seq) == ((a, seq_a) if newer == "A" else (b, seq_b))


def test_save_across_the_wrap(fw: drivecore.Firmware) -> None:
    m = RamMedium(fw, 256, 4, 8)
    _two_copies(m, 0xFFFFFFFE, 0xFFFFFFFF)
    assert m.save(b"wrapped") == fw.lib.HDC_STORE_OK
    assert m.load() == (fw.lib.HDC_STORE_OK, b"wrapped", 0)       # into A, sequence 0
    assert m.copies()[0] == Copy(0, b"wrapped")
    assert m.save(b"after") == fw.lib.HDC_STORE_OK
    assert m.load() == (fw.lib.HDC_STORE_OK, b"after", 1)         # into B
    assert m.copies()[1] == Copy(1, b"after")


# where in the newest copy one byte goes bad: offsets relative to the slot start
_CORRUPT = {"magic": 0, "sequence": 5, "length": 8, "crc": 15, "payload_first": 16,
            "payload_last": 16 + 99}


@pytest.mark.parametrize("where", sorted(_CORRUPT))
def test_a_corrupt_newest_copy_falls_back_to_the_older(fw: drivecore.Firmware, where: str
                                                       ) -> None:
    m = RamMedium(fw, 256, 4, 8)
    older, newest = pattern(100, 1), pattern(100, 2)
    assert m.save(older) == fw.lib.HDC_STORE_OK      # A, seq 1
    assert m.save(newest) == fw.lib.HDC_STORE_OK     # B, seq 2
    off = m.slot_size + _CORRUPT[where]
    m.poke(off, m.image()[off] ^ 0x10)
    assert m.load() == (fw.lib.HDC_STORE_OK, older, 1)
    # the next save goes over the corrupt copy, never over the only good one
    slot_a = m.slot(0)
    assert m.save(b"next") == fw.lib.HDC_STORE_OK
    assert m.slot(0) == slot_a
    assert m.load() == (fw.lib.HDC_STORE_OK, b"next", 2)


def test_a_header_claiming_a_huge_length_is_not_read_past_the_medium(
        fw: drivecore.Firmware) -> None:
    """A corrupt length must not make the store read outside the slot (the RAM medium would
    answer E_RANGE and the load would fail with E_IO instead of using the good copy)."""
    m = RamMedium(fw, 256, 4, 8)
    a, _ = _two_copies(m, 1, 2)
    for bad_length in (m.slot_size, 0xFFFFFFF0, fw.lib.HDC_STORE_MAX_PAYLOAD + 8):
        img = bytearray(m.image())
        struct.pack_into("<I", img, m.slot_size + 8, bad_length)
        m.restore(bytes(img))
        assert m.load() == (fw.lib.HDC_STORE_OK, a, 1)


@pytest.mark.parametrize("geometry,too_big", [
    ((2048, 2, 8), 1025),          # over HDC_STORE_MAX_PAYLOAD
    ((256, 2, 8), 256 - 16 + 1),   # over the slot: 240 bytes of room
    ((256, 2, 64), 256 - 64 + 1),  # header span 64 with 64-byte write units
])
def test_too_big_a_payload_is_refused_and_changes_nothing(
        fw: drivecore.Firmware, geometry: tuple[int, int, int], too_big: int) -> None:
    m = RamMedium(fw, *geometry)
    assert m.save(b"kept") == fw.lib.HDC_STORE_OK
    before, ops = m.image(), m.ops
    assert m.save(pattern(too_big, 3)) == fw.lib.HDC_STORE_E_ARG
    assert m.image() == before and m.ops == ops
    assert m.save(pattern(too_big - 1, 3)) == fw.lib.HDC_STORE_OK   # the limit itself fits
    assert m.load() == (fw.lib.HDC_STORE_OK, pattern(too_big - 1, 3), 2)


def test_a_too_small_load_buffer_is_an_error_and_is_not_overrun(fw: drivecore.Firmware) -> None:
    m = RamMedium(fw, 256, 4, 8)
    assert m.save(pattern(50, 1)) == fw.lib.HDC_STORE_OK
    assert m.save(pattern(100, 2)) == fw.lib.HDC_STORE_OK
    ffi, lib = fw.ffi, fw.lib
    buf = ffi.new("uint8_t[]", 200)
    ffi.memmove(buf, b"\xaa" * 200, 200)
    length = ffi.new("uint32_t *", 77)
    seq = ffi.new("uint32_t *", 77)
    # the newest (100 bytes) does not fit: an error, not the older 50-byte set (a roll-back)
    assert lib.hdc_store_load(m.flash, buf, 99, length, seq) == lib.HDC_STORE_E_ARG
    assert bytes(ffi.buffer(buf, 200)) == b"\xaa" * 200
    assert (length[0], seq[0]) == (0, 0)
    assert lib.hdc_store_load(m.flash, buf, 100, length, seq) == lib.HDC_STORE_OK
    assert bytes(ffi.buffer(buf, 200)) == pattern(100, 2) + b"\xaa" * 100
    assert (length[0], seq[0]) == (100, 2)


def test_erase_empties_the_medium(fw: drivecore.Firmware) -> None:
    m = RamMedium(fw, 256, 4, 8)
    assert m.save(b"one") == fw.lib.HDC_STORE_OK and m.save(b"two") == fw.lib.HDC_STORE_OK
    assert m.erase() == fw.lib.HDC_STORE_OK
    assert m.image() == b"\xff" * m.size
    assert m.load()[0] == fw.lib.HDC_STORE_EMPTY
    assert m.save(b"three") == fw.lib.HDC_STORE_OK
    assert m.load() == (fw.lib.HDC_STORE_OK, b"three", 1)


@pytest.mark.parametrize("geometry", [
    (256, 3, 8),      # odd page count: no two equal slots
    (256, 1, 8),
    (256, 2, 128),    # write unit over the 64-byte chunk buffer
    (8, 2, 8),        # a slot of 8 bytes cannot hold the 16-byte header
])
def test_unusable_geometry_is_refused(fw: drivecore.Firmware, geometry: tuple[int, int, int]
                                      ) -> None:
    m = RamMedium(fw, *geometry)
    lib = fw.lib
    assert m.save(b"x") == lib.HDC_STORE_E_ARG
    assert m.load()[0] == lib.HDC_STORE_E_ARG
    assert m.erase() == lib.HDC_STORE_E_ARG
    assert m.ops == 0 and m.image() == b"\xff" * m.size


def test_null_arguments_are_refused(fw: drivecore.Firmware) -> None:
    m = RamMedium(fw)
    ffi, lib = fw.ffi, fw.lib
    buf = ffi.new("uint8_t[]", 8)
    n = ffi.new("uint32_t *")
    assert lib.hdc_store_save(ffi.NULL, buf, 1) == lib.HDC_STORE_E_ARG
    assert lib.hdc_store_save(m.flash, ffi.NULL, 1) == lib.HDC_STORE_E_ARG
    assert lib.hdc_store_load(ffi.NULL, buf, 8, n, ffi.NULL) == lib.HDC_STORE_E_ARG
    assert lib.hdc_store_load(m.flash, ffi.NULL, 8, n, ffi.NULL) == lib.HDC_STORE_E_ARG
    assert lib.hdc_store_erase(ffi.NULL) == lib.HDC_STORE_E_ARG
    ops = ffi.new("hdc_flash_ops *", {"read": m.flash.ops.read,
                                      "erase_page": m.flash.ops.erase_page})
    bad = ffi.new("hdc_flash *", {"ops": ops, "ctx": m.flash.ctx, "page_size": 256,
                                  "page_count": 8, "write_unit": 8})
    assert lib.hdc_store_save(bad, buf, 1) == lib.HDC_STORE_E_ARG     # an op missing


# --- a medium in Python: every op the store makes is recorded, and faults can be injected ---

class SpyMedium:
    """Wraps a RAM medium; logs each op and can corrupt reads or fail them."""

    def __init__(self, fw: drivecore.Firmware, page_size: int = 256, page_count: int = 4,
                 write_unit: int = 8) -> None:
        self.inner = RamMedium(fw, page_size, page_count, write_unit)
        self.log: list[tuple[str, int, int]] = []
        self.flip_reads_at: int | None = None     # offset whose read byte is flipped
        self.fail_reads = False
        ffi, inner = fw.ffi, self.inner.flash

        @ffi.callback("int(void *, uint32_t, uint8_t *, uint32_t)")
        def read(ctx: Any, offset: int, dst: Any, n: int) -> int:
            if self.fail_reads:
                return int(fw.lib.HDC_FLASH_E_IO)
            rc = int(inner.ops.read(inner.ctx, offset, dst, n))
            f = self.flip_reads_at
            if rc == 0 and f is not None and offset <= f < offset + n:
                dst[f - offset] ^= 0x01
            return rc

        @ffi.callback("int(void *, uint32_t)")
        def erase_page(ctx: Any, page: int) -> int:
            self.log.append(("erase", page, 0))
            return int(inner.ops.erase_page(inner.ctx, page))

        @ffi.callback("int(void *, uint32_t, const uint8_t *, uint32_t)")
        def program(ctx: Any, offset: int, src: Any, n: int) -> int:
            self.log.append(("program", offset, n))
            return int(inner.ops.program(inner.ctx, offset, src, n))

        self._keep = (read, erase_page, program)
        self.ops = ffi.new("hdc_flash_ops *", {"read": read, "erase_page": erase_page,
                                               "program": program})
        self.flash = ffi.new("hdc_flash *", {"ops": self.ops, "ctx": ffi.NULL,
                                             "page_size": page_size, "page_count": page_count,
                                             "write_unit": write_unit})


def test_save_erases_the_other_slot_then_programs_payload_chunks_and_the_header_last(
        fw: drivecore.Firmware) -> None:
    spy = SpyMedium(fw, 256, 4, 8)          # slots of 2 pages: A = pages 0-1, B = 2-3
    assert save(fw, spy.flash, pattern(150, 1)) == fw.lib.HDC_STORE_OK
    assert save(fw, spy.flash, pattern(150, 2)) == fw.lib.HDC_STORE_OK
    spy.log.clear()
    assert save(fw, spy.flash, pattern(150, 3)) == fw.lib.HDC_STORE_OK   # into A again
    assert spy.log == [("erase", 0, 0), ("erase", 1, 0),
                       ("program", 16, 64), ("program", 80, 64), ("program", 144, 24),
                       ("program", 0, 16)]


def test_a_bad_read_back_is_reported_and_the_old_set_kept(fw: drivecore.Firmware) -> None:
    spy = SpyMedium(fw, 256, 4, 8)
    assert save(fw, spy.flash, b"old set") == fw.lib.HDC_STORE_OK          # A
    # a payload cell of slot B reads back wrong: caught before the header is written
    spy.flip_reads_at = 512 + 16 + 3
    assert save(fw, spy.flash, b"new set") == fw.lib.HDC_STORE_E_VERIFY
    assert not any(op == ("program", 512, 16) for op in spy.log)   # no header for it
    spy.flip_reads_at = None
    assert load(fw, spy.flash) == (fw.lib.HDC_STORE_OK, b"old set", 1)
    # a header cell that reads back wrong
    spy.flip_reads_at = 512 + 2
    assert save(fw, spy.flash, b"new set") == fw.lib.HDC_STORE_E_VERIFY


def test_a_failing_medium_is_an_io_error(fw: drivecore.Firmware) -> None:
    spy = SpyMedium(fw)
    assert save(fw, spy.flash, b"x") == fw.lib.HDC_STORE_OK
    spy.fail_reads = True
    assert load(fw, spy.flash)[0] == fw.lib.HDC_STORE_E_IO
    n = len(spy.log)
    assert save(fw, spy.flash, b"y") == fw.lib.HDC_STORE_E_IO
    assert len(spy.log) == n           # it could not find the newest copy: it touched nothing
