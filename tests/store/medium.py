"""Test-side helpers for the parameter store: the RAM medium behind a small Python face, and
an independent encoder/decoder of the on-flash copy format (so the tests pin the format a
host tool would read, instead of trusting the C code to check itself)."""
from __future__ import annotations

import struct
import zlib
from dataclasses import dataclass
from typing import Any

import drivecore

MAGIC = 0x50434448          # "HDCP" in a little-endian dump
HEADER_BYTES = 16


def span(write_unit: int) -> int:
    """Bytes the header takes in flash: rounded up to whole write units."""
    return -(-HEADER_BYTES // write_unit) * write_unit


def encode_copy(sequence: int, payload: bytes, write_unit: int) -> bytes:
    """A copy as the store writes it: header (padded) then payload (padded with 0xFF)."""
    fields = struct.pack("<III", MAGIC, sequence & 0xFFFFFFFF, len(payload))
    crc = zlib.crc32(fields + payload) & 0xFFFFFFFF
    head = (fields + struct.pack("<I", crc)).ljust(span(write_unit), b"\xff")
    pad = -len(payload) % write_unit
    return head + payload + b"\xff" * pad


@dataclass(frozen=True)
class Copy:
    sequence: int
    payload: bytes


def decode_slot(slot: bytes, write_unit: int) -> Copy | None:
    """The copy in one slot's bytes, or None when it is not a complete, valid copy."""
    magic, seq, length, crc = struct.unpack_from("<IIII", slot, 0)
    start = span(write_unit)
    if magic != MAGIC or length > len(slot) - start:
        return None
    payload = slot[start:start + length]
    if zlib.crc32(slot[:12] + payload) & 0xFFFFFFFF != crc:
        return None
    return Copy(seq, payload)


class RamMedium:
    """One hdc_ram_flash and the hdc_flash that uses it."""

    def __init__(self, fw: drivecore.Firmware, page_size: int = 256, page_count: int = 8,
                 write_unit: int = 8) -> None:
        self.fw = fw
        self.ffi = fw.ffi
        self.lib = fw.lib
        self.rf = self.ffi.new("hdc_ram_flash *")
        self.flash = self.ffi.new("hdc_flash *")
        assert self.lib.hdc_ram_flash_init(self.rf, self.flash, page_size, page_count, write_unit)
        self.page_size = page_size
        self.page_count = page_count
        self.write_unit = write_unit
        self.size = page_size * page_count
        self.slot_size = self.size // 2

    # --- the medium ---------------------------------------------------------------------
    def image(self) -> bytes:
        return bytes(self.ffi.buffer(self.rf.mem, self.size))

    def restore(self, image: bytes) -> None:
        assert len(image) == self.size
        self.ffi.memmove(self.rf.mem, image, len(image))

    def poke(self, offset: int, value: int) -> None:
        """Changes one byte behind the medium's back (a flipped bit, a bad cell)."""
        self.rf.mem[offset] = value

    def cut_after(self, n: int, tear: bool = False) -> None:
        self.lib.hdc_ram_flash_cut_after(self.rf, n, tear)

    def reboot(self) -> None:
        self.lib.hdc_ram_flash_cut_after(self.rf, -1, False)

    @property
    def ops(self) -> int:
        """Erase and program operations so far (torn ones included)."""
        return int(self.rf.erases) + int(self.rf.programs)

    def slot(self, index: int) -> bytes:
        img = self.image()
        return img[index * self.slot_size:(index + 1) * self.slot_size]

    def copies(self) -> list[Copy | None]:
        return [decode_slot(self.slot(i), self.write_unit) for i in (0, 1)]

    # --- the store ----------------------------------------------------------------------
    def save(self, payload: bytes) -> int:
        return save(self.fw, self.flash, payload)

    def load(self, capacity: int | None = None) -> tuple[int, bytes, int]:
        return load(self.fw, self.flash, capacity)

    def erase(self) -> int:
        return int(self.lib.hdc_store_erase(self.flash))


def save(fw: drivecore.Firmware, flash: Any, payload: bytes) -> int:
    buf = fw.ffi.new("uint8_t[]", max(1, len(payload)))
    fw.ffi.memmove(buf, payload, len(payload))
    return int(fw.lib.hdc_store_save(flash, buf, len(payload)))


def load(fw: drivecore.Firmware, flash: Any, capacity: int | None = None
         ) -> tuple[int, bytes, int]:
    """(status, payload, sequence); payload empty unless the status is OK."""
    cap = fw.lib.HDC_STORE_MAX_PAYLOAD if capacity is None else capacity
    buf = fw.ffi.new("uint8_t[]", max(1, cap))
    length = fw.ffi.new("uint32_t *", 0xDEAD)
    seq = fw.ffi.new("uint32_t *", 0xDEAD)
    st = int(fw.lib.hdc_store_load(flash, buf, cap, length, seq))
    data = bytes(fw.ffi.buffer(buf, length[0])) if st == fw.lib.HDC_STORE_OK else b""
    return st, data, int(seq[0])


def pattern(n: int, seed: int) -> bytes:
    """Deterministic payload bytes; two seeds less than 256 apart differ at every position
    (0x35 is odd), so any mix of two payloads is visible."""
    return bytes((i * 7 + (i >> 8) * 3 + seed * 0x35) & 0xFF for i in range(n))
