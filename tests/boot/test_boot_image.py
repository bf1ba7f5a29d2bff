"""The image header and the flash map: the Python packer (host/flash/image.py) and the C parser
(boot_image.c) agree on every field; the marks, CRC and key id are the same bytes on both
sides; the header check refuses in the bootloader's order; a slot is classified from flash;
the slot writer never writes outside its slot."""
from __future__ import annotations

import hashlib
import os
import random
import struct

import pytest
from cryptography.hazmat.primitives.asymmetric.ed25519 import Ed25519PrivateKey

from host.flash import image, keys

from . import bootcore
from .bootcore import FLASH_BASE, SLOT_BASE, RamArray, sign


def c_parse(boot, data: bytes):
    h = boot.ffi.new("hdc_boot_header *")
    r = boot.lib.hdc_boot_header_parse(data, len(data), h)
    return r, h


def test_the_c_enums_are_the_python_constants(boot) -> None:
    lib = boot.lib
    assert lib.HDC_BOOT_MAGIC == image.MAGIC == struct.unpack("<I", b"HDCI")[0]
    assert (lib.HDC_BOOT_HEADER_FORMAT, lib.HDC_BOOT_HEADER_AREA_BYTES) == (image.FORMAT, image.AREA)
    assert (lib.HDC_BOOT_SIGNED_BYTES, lib.HDC_BOOT_HEADER_BYTES) == (image.SIGNED, image.HEADER)
    assert (lib.HDC_BOOT_MARK_INSTALLED, lib.HDC_BOOT_MARK_TRIED, lib.HDC_BOOT_MARK_CONFIRMED) == (
        image.MARK_INSTALLED, image.MARK_TRIED, image.MARK_CONFIRMED)
    assert (lib.HDC_BOOT_SLOT_A_BASE, lib.HDC_BOOT_SLOT_B_BASE) == (image.SLOT_BASES[0], image.SLOT_BASES[1])
    assert (lib.HDC_BOOT_SLOT_BYTES, lib.HDC_BOOT_PAYLOAD_MAX) == (image.SLOT_BYTES, image.PAYLOAD_MAX)
    assert (lib.HDC_BOOT_HW_STM32G474_REV1, lib.HDC_BOOT_HW_LINUX_X86_64) == (
        image.HW_STM32G474_REV1, image.HW_LINUX_X86_64)
    assert lib.HDC_BOOT_CONFIRM_CYCLES == 1000
    for reason in image.Reason:
        assert getattr(lib, f"HDC_BOOT_R_{reason.name}" if reason else "HDC_BOOT_OK") == reason


def test_the_flash_map_of_the_design(boot) -> None:
    lib = boot.lib
    # section 1: bootloader 48 KiB, two 208 KiB slots, 40 KiB reserved, 8 KiB store = 512 KiB
    regions = [(lib.HDC_BOOT_LOADER_BASE, lib.HDC_BOOT_LOADER_BYTES),
               (lib.HDC_BOOT_SLOT_A_BASE, lib.HDC_BOOT_SLOT_BYTES),
               (lib.HDC_BOOT_SLOT_B_BASE, lib.HDC_BOOT_SLOT_BYTES),
               (lib.HDC_BOOT_RESERVED_REGION_BASE, lib.HDC_BOOT_RESERVED_REGION_BYTES),
               (lib.HDC_BOOT_STORE_BASE, lib.HDC_BOOT_STORE_BYTES)]
    at = lib.HDC_BOOT_FLASH_BASE
    for base, size in regions:
        assert base == at and base % 0x2000 == 0 and size % 0x2000 == 0
        at += size
    assert at == lib.HDC_BOOT_FLASH_BASE + lib.HDC_BOOT_FLASH_BYTES == 0x08080000
    assert lib.HDC_BOOT_STORE_BASE == 0x0807E000           # the store did not move
    assert lib.HDC_BOOT_PAYLOAD_MAX == 212_480
    assert lib.hdc_boot_map_load_address(0) == 0x0800C200
    assert lib.hdc_boot_map_load_address(1) == 0x08040200
    assert lib.hdc_boot_map_other(0) == 1 and lib.hdc_boot_map_other(1) == 0
    assert lib.hdc_boot_map_other(-1) == -1


@pytest.mark.parametrize("address,size,slot", [
    (0x0800C000, 0x34000, 0), (0x0800C000, 1, 0), (0x0803FFFF, 1, 0),
    (0x08040000, 0x34000, 1), (0x08073FFF, 1, 1),
    (0x0800BFFF, 2, -1),            # straddles bootloader and slot A
    (0x0803FFFF, 2, -1),            # straddles A and B
    (0x08073FFF, 2, -1),            # B into the reserved pages
    (0x08000000, 0x100, -1),        # bootloader
    (0x0807E000, 0x2000, -1),       # store
    (0x0800C000, 0, -1),            # empty range
    (0x0800C000, 0x34001, -1),      # one byte too many
    (0x08040000, 0xFFFFFFFF, -1),   # would wrap 32 bits
    (0xFFFFFFFF, 2, -1),
])
def test_slot_of_a_range(boot, address: int, size: int, slot: int) -> None:
    assert boot.lib.hdc_boot_map_slot_of(address, size) == slot


def test_the_map_fits_only_a_whole_array_medium(boot) -> None:
    m = RamArray(boot)
    assert boot.lib.hdc_boot_map_fits(m.flash)
    small = boot.ffi.new("hdc_flash *", {"ops": m.flash.ops, "ctx": m.flash.ctx, "page_size": 2048,
                                         "page_count": 128, "write_unit": 8})
    assert not boot.lib.hdc_boot_map_fits(small)
    dbank0 = boot.ffi.new("hdc_flash *", {"ops": m.flash.ops, "ctx": m.flash.ctx, "page_size": 4096,
                                          "page_count": 128, "write_unit": 8})
    assert boot.lib.hdc_boot_map_fits(dbank0)           # STM32 single-bank pages fit too
    odd = boot.ffi.new("hdc_flash *", {"ops": m.flash.ops, "ctx": m.flash.ctx, "page_size": 2048,
                                       "page_count": 256, "write_unit": 16})
    assert not boot.lib.hdc_boot_map_fits(odd)          # a mark is one 8-byte unit


def test_c_and_python_agree_on_every_header_field(boot, keyset) -> None:
    rng = random.Random(16)
    for n in range(200):
        payload = rng.randbytes(rng.randint(1, 3000))
        slot = n % 2
        version = f"{rng.randint(0, 255)}.{rng.randint(0, 255)}.{rng.randint(0, 255)}"
        text = "".join(rng.choice("0123456789abcdef.+-") for _ in range(rng.randint(0, 32)))
        img = sign(keyset, payload, slot, version, build=rng.randint(0, 255), version_string=text,
                   linked=bool(n & 2))
        py = image.parse_header(img)
        r, c = c_parse(boot, img[:image.HEADER])
        assert r == 0
        assert (c.magic, c.format, c.area_size) == (py.magic, py.format, py.area_size)
        assert (c.hardware_id, c.flags, c.load_address) == (py.hardware_id, py.flags, py.load_address)
        assert (c.payload_length, c.version_code, c.key_id) == (py.payload_length, py.version_code, py.key_id)
        assert bytes(c.payload_sha256) == py.payload_sha256 == hashlib.sha256(payload).digest()
        assert bytes(c.version) == py.version == text.encode().ljust(32, b"\0")
        assert bytes(c.reserved) == py.reserved == b"\0" * 32
        assert bytes(c.signature) == py.signature
        assert py.load_address == image.SLOT_BASES[slot] + 512 and py.payload_length == len(payload)
        assert img[image.HEADER:image.AREA] == b"\xff" * (image.AREA - image.HEADER)
        # and the C check accepts it, for its slot only
        h = boot.ffi.new("hdc_boot_header *")
        assert boot.lib.hdc_boot_header_check(img, image.HEADER, slot, keyset.config, h) == 0
        assert boot.lib.hdc_boot_header_check(img, image.HEADER, 1 - slot, keyset.config, h) == \
            image.Reason.LOAD_ADDRESS


def test_field_offsets_are_the_documented_ones(boot, keyset) -> None:
    img = sign(keyset, b"x" * 100, 1, "1.2.3", build=4, version_string="1.2.3+abc")
    assert img[0:4] == b"HDCI"
    assert struct.unpack_from("<HHIIIIII", img, 4) == (
        1, 512, image.HW_LINUX_X86_64, 0, 0x08040200, 100, 0x01020304,
        keys.key_id(keyset.image_pubs[0]))
    assert img[0x20:0x40] == hashlib.sha256(b"x" * 100).digest()
    assert img[0x40:0x60] == b"1.2.3+abc".ljust(32, b"\0")
    keyset.image_keys[0].public_key().verify(img[0x80:0xC0], img[:0x80])


def test_key_id_and_fingerprint_are_the_same_in_c(boot) -> None:
    for _ in range(20):
        pub = keys.public_raw(Ed25519PrivateKey.generate())
        assert boot.lib.hdc_boot_key_id(pub) == keys.key_id(pub)
        assert keys.key_id(pub) == int.from_bytes(hashlib.sha256(pub).digest()[:4], "little")


def test_marks_are_the_same_bytes_on_both_sides(boot) -> None:
    ffi, lib = boot.ffi, boot.lib
    out = ffi.new("uint8_t[8]")
    for seq in (0, 1, 2, 0x7FFFFFFF, 0x80000000, 0xFFFFFFFF, 0x12345678):
        lib.hdc_boot_mark_installed_bytes(seq, out)
        assert bytes(out) == image.installed_mark(seq)
    lib.hdc_boot_mark_value(lib.HDC_BOOT_MARK_KIND_TRIED, out)
    assert bytes(out) == image.TRIED_VALUE
    lib.hdc_boot_mark_value(lib.HDC_BOOT_MARK_KIND_CONFIRMED, out)
    assert bytes(out) == image.CONFIRMED_VALUE == b"CONFIRMD"
    # CRC-16/CCITT-FALSE: the catalogue check value of "123456789" is 0x29B1
    assert lib.hdc_boot_crc16(b"123456789", 9) == 0x29B1


def test_sequence_order_is_wrap_safe(boot) -> None:
    newer = boot.lib.hdc_boot_seq_newer
    assert newer(2, 1) and not newer(1, 2) and not newer(5, 5)
    assert newer(0, 0xFFFFFFFF) and not newer(0xFFFFFFFF, 0)
    assert newer(0x7FFFFFFF, 0) and not newer(0x80000000, 0)


@pytest.mark.parametrize("change,reason", [
    (lambda b: b.__setitem__(0, b[0] ^ 0x01), image.Reason.MAGIC),         # 1 bit off
    (lambda b: b.__setitem__(slice(0, 4), b"\x00\x00\x00\x00"), image.Reason.EMPTY),
    (lambda b: b.__setitem__(slice(0, 4), b"\xff\xff\xff\xff"), image.Reason.EMPTY),
    (lambda b: b.__setitem__(4, 2), image.Reason.FORMAT),
    (lambda b: b.__setitem__(7, 1), image.Reason.FORMAT),                  # area size 256
    (lambda b: b.__setitem__(0x0C, 2), image.Reason.FORMAT),               # unknown flag
    (lambda b: b.__setitem__(0x60, 1), image.Reason.FORMAT),               # reserved used
])
def test_parse_refuses_what_is_not_format_1(boot, keyset, change, reason) -> None:
    b = bytearray(sign(keyset, b"p" * 64, 0))
    change(b)
    assert c_parse(boot, bytes(b[:image.HEADER]))[0] == reason
    with pytest.raises(image.ImageError) as e:
        image.check_header(bytes(b), public_keys=keyset.image_pubs)
    assert e.value.reason == reason


def test_header_check_runs_in_the_bootloaders_order(boot, keyset) -> None:
    """Hardware id before load address before length before key before signature: each
    field refused with its own reason, by C and Python alike."""
    other = Ed25519PrivateKey.generate()
    h = boot.ffi.new("hdc_boot_header *")
    cases = [
        (sign(keyset, b"p", 0, hardware_id=image.HW_STM32G474_REV1), 0, image.Reason.HARDWARE),
        (sign(keyset, b"p", 1), 0, image.Reason.LOAD_ADDRESS),
        (sign(keyset, b"p", 0, key=other), 0, image.Reason.KEY),
        (sign(keyset, b"p", 0, key=other, hardware_id=image.HW_STM32G474_REV1), 0, image.Reason.HARDWARE),
    ]
    forged = bytearray(sign(keyset, b"p", 0))
    forged[0x18] ^= 0x01                    # version code changed after signing
    cases.append((bytes(forged), 0, image.Reason.SIGNATURE))
    long_ = bytearray(sign(keyset, b"p", 0))
    long_[0x14:0x18] = struct.pack("<I", image.PAYLOAD_MAX + 1)
    cases.append((bytes(long_), 0, image.Reason.LENGTH))
    zero = bytearray(sign(keyset, b"p", 0))
    zero[0x14:0x18] = b"\0\0\0\0"
    cases.append((bytes(zero), 0, image.Reason.LENGTH))
    for img, slot, reason in cases:
        assert boot.lib.hdc_boot_header_check(img, image.HEADER, slot, keyset.config, h) == reason
        with pytest.raises(image.ImageError) as e:
            image.check_header(img, public_keys=keyset.image_pubs, hardware_id=keyset.hardware_id,
                               slot=slot)
        assert e.value.reason == reason


def test_the_second_image_key_slot_is_honoured(boot) -> None:
    ks = bootcore.new_keyset(boot, image_keys=2)
    h = boot.ffi.new("hdc_boot_header *")
    for k in ks.image_keys:
        img = sign(ks, b"q" * 10, 0, key=k)
        assert boot.lib.hdc_boot_header_check(img, image.HEADER, 0, ks.config, h) == 0
    ks.c_keys.image_key_count = 1           # the second slot unused: its key is not trusted
    img = sign(ks, b"q" * 10, 0, key=ks.image_keys[1])
    assert boot.lib.hdc_boot_header_check(img, image.HEADER, 0, ks.config, h) == image.Reason.KEY


def place(m: RamArray, img: bytes, slot: int, marks: dict[int, bytes] | None = None) -> None:
    m.write(SLOT_BASE[slot], img)
    for off, value in (marks or {}).items():
        m.write(SLOT_BASE[slot] + off, value)


def classify(boot, m: RamArray, ks, slot: int):
    info = boot.ffi.new("hdc_boot_slot_info *")
    boot.lib.hdc_boot_classify(m.flash, ks.config, slot, info)
    return info


def test_classify_reads_class_reason_and_marks_from_flash(boot, keyset) -> None:
    lib = boot.lib
    payload = os.urandom(5001)
    img = sign(keyset, payload, 1, "2.0.0")
    m = RamArray(boot)
    info = classify(boot, m, keyset, 1)
    assert (info.cls, info.reason, info.candidate) == (lib.HDC_BOOT_EMPTY, image.Reason.EMPTY, False)
    place(m, img, 1)
    info = classify(boot, m, keyset, 1)
    assert (info.cls, info.reason, info.candidate) == (lib.HDC_BOOT_VALID, image.Reason.NOT_INSTALLED, False)
    assert info.header.version_code == image.version_code("2.0.0")
    place(m, img, 1, {image.MARK_INSTALLED: image.installed_mark(7)})
    info = classify(boot, m, keyset, 1)
    assert (info.reason, info.candidate, info.sequence, info.tried, info.confirmed) == (0, True, 7, False, False)
    place(m, img, 1, {image.MARK_TRIED: image.TRIED_VALUE})
    assert classify(boot, m, keyset, 1).tried
    place(m, img, 1, {image.MARK_CONFIRMED: image.CONFIRMED_VALUE})
    info = classify(boot, m, keyset, 1)
    assert info.confirmed and info.confirmed_mark == lib.HDC_BOOT_MARK_SET
    # one payload byte changed: damaged by the hash, marks or not
    m.write(SLOT_BASE[1] + 512 + 4000, bytes([payload[4000] ^ 0x80]))
    info = classify(boot, m, keyset, 1)
    assert (info.cls, info.reason, info.candidate) == (lib.HDC_BOOT_DAMAGED, image.Reason.HASH, False)
    # the same image in the other slot: foreign (signature good, load address not this slot's)
    m2 = RamArray(boot)
    place(m2, img, 0, {image.MARK_INSTALLED: image.installed_mark(1)})
    info = classify(boot, m2, keyset, 0)
    assert (info.cls, info.reason, info.candidate) == (lib.HDC_BOOT_FOREIGN, image.Reason.LOAD_ADDRESS, False)


def test_classify_maps_ecc_errors_as_the_design_says(boot, keyset) -> None:
    """A torn double word reads back as an ECC error: in the header -> damaged; in the
    installed mark -> not installed; in the tried mark -> tried; in the confirmed mark -> not
    confirmed; in the payload -> damaged."""
    lib = boot.lib
    img = sign(keyset, os.urandom(3000), 0)
    full = {image.MARK_INSTALLED: image.installed_mark(3), image.MARK_TRIED: image.TRIED_VALUE,
            image.MARK_CONFIRMED: image.CONFIRMED_VALUE}

    def with_ecc(at: int):
        m = RamArray(boot)
        place(m, img, 0, full)
        m.mark_ecc(SLOT_BASE[0] + at)
        return classify(boot, m, keyset, 0)

    info = with_ecc(0x40)
    assert (info.cls, info.reason) == (lib.HDC_BOOT_DAMAGED, image.Reason.ECC)
    info = with_ecc(image.MARK_INSTALLED)
    assert info.installed_mark == lib.HDC_BOOT_MARK_UNREADABLE and not info.candidate
    assert info.reason == image.Reason.NOT_INSTALLED
    m = RamArray(boot)
    place(m, img, 0, {image.MARK_INSTALLED: image.installed_mark(3)})
    m.mark_ecc(SLOT_BASE[0] + image.MARK_TRIED)
    info = classify(boot, m, keyset, 0)
    assert info.tried and info.tried_mark == lib.HDC_BOOT_MARK_UNREADABLE and info.candidate
    info = with_ecc(image.MARK_CONFIRMED)
    assert not info.confirmed and info.candidate
    info = with_ecc(512 + 2048)
    assert (info.cls, info.reason) == (lib.HDC_BOOT_DAMAGED, image.Reason.ECC)
    # with ECC mode off the same medium reads the (torn) bytes: a mark that is not the constant
    m = RamArray(boot, ecc=False)
    place(m, img, 0, {image.MARK_INSTALLED: image.installed_mark(3), image.MARK_CONFIRMED: b"CONFIRMx"})
    assert not classify(boot, m, keyset, 0).confirmed


def test_a_torn_installed_mark_is_not_installed(boot, keyset) -> None:
    img = sign(keyset, b"z" * 100, 0)
    mark = image.installed_mark(9)
    for i in range(8):
        for bit in range(8):
            m = RamArray(boot, ecc=False)
            bad = bytearray(mark)
            bad[i] ^= 1 << bit
            place(m, img, 0, {image.MARK_INSTALLED: bytes(bad)})
            assert not classify(boot, m, keyset, 0).candidate


def test_the_slot_writer_refuses_everything_outside_its_slot(boot) -> None:
    ffi, lib = boot.ffi, boot.lib
    m = RamArray(boot)
    cfg = ffi.new("hdc_boot_config *")
    w = ffi.new("hdc_boot_slot_writer *")
    assert lib.hdc_boot_slot_writer_open(w, m.flash, 1, cfg)
    before = m.snapshot()
    rng = lib.HDC_FLASH_E_RANGE
    assert lib.hdc_boot_slot_erase(w, 0x34000, 1) == rng
    assert lib.hdc_boot_slot_erase(w, 0x37FFF, 2) == rng
    assert lib.hdc_boot_slot_erase(w, 0, 0) == rng
    assert lib.hdc_boot_slot_erase(w, 0x100, 0xFFFFFFFF) == rng
    assert lib.hdc_boot_slot_program(w, 0x34000, b"\0" * 8, 8) == rng
    assert lib.hdc_boot_slot_program(w, 0x37FF8, b"\0" * 16, 16) == rng
    assert lib.hdc_boot_slot_program(w, 0x1F8, b"\0" * 8, 8) == rng      # header area: not payload
    assert lib.hdc_boot_slot_program(w, 0xFFFFFFF8, b"\0" * 16, 16) == rng
    assert m.snapshot() == before and m.ops == 0
    assert not lib.hdc_boot_slot_writer_open(w, m.flash, -1, cfg)
    assert lib.hdc_boot_slot_erase(w, 0, 1) == rng
    assert lib.hdc_boot_mark_tried(m.flash, -1) == rng
    assert m.ops == 0


def test_erase_does_the_header_page_first_and_only_the_slot(boot) -> None:
    ffi, lib = boot.ffi, boot.lib
    m = RamArray(boot)
    m.write(FLASH_BASE, b"\x00" * 0x80000)          # everything programmed
    cfg = ffi.new("hdc_boot_config *")
    w = ffi.new("hdc_boot_slot_writer *")
    assert lib.hdc_boot_slot_writer_open(w, m.flash, 0, cfg)
    m.cut_after(1)                                  # only the first erase happens
    assert lib.hdc_boot_slot_erase(w, 0x10000, 0x4000) != 0
    assert m.read(SLOT_BASE[0], 2048) == b"\xff" * 2048          # the header page went first
    assert m.read(SLOT_BASE[0] + 0x10000, 0x4000) == b"\0" * 0x4000
    m.power_back()
    assert lib.hdc_boot_slot_erase(w, 0x10000, 0x4000 + 1) == 0   # 9 pages: 1 byte into the 9th
    snap = m.read(FLASH_BASE, 0x80000)
    erased = {i for i in range(256) if snap[i * 2048:(i + 1) * 2048] == b"\xff" * 2048}
    first = (SLOT_BASE[0] - FLASH_BASE) // 2048
    assert erased == {first} | set(range(first + 32, first + 41))


def test_download_refusals_and_their_nrcs(boot, keyset) -> None:
    """The NRC of each refusal boot_update makes itself (design 4.4), and the running image
    untouched after each."""
    lib = boot.lib
    m = RamArray(boot)
    bootcore.factory(boot, m, keyset, os.urandom(3000))
    good = sign(keyset, os.urandom(7000), 1, "1.1.0")
    start = m.snapshot()

    def fresh():
        m.restore(start)
        return bootcore.Bootloader(boot, m, keyset)

    B, A = SLOT_BASE[1], SLOT_BASE[0]
    bl = fresh()
    u = bl.update
    ops = m.ops
    assert lib.hdc_boot_update_erase(u, A, 4096) == 0x31           # the protected slot
    assert lib.hdc_boot_update_erase(u, 0x08000000, 2048) == 0x31  # the bootloader
    assert lib.hdc_boot_update_erase(u, 0x0807E000, 2048) == 0x31  # the store
    assert lib.hdc_boot_update_erase(u, B + 0x37000, 0x2000) == 0x31   # runs out of B
    assert lib.hdc_boot_update_begin(u, B, len(good)) == 0x70      # nothing erased yet
    assert lib.hdc_boot_update_block(u, good, 10) == 0x24          # no download open
    assert lib.hdc_boot_update_end(u) == 0x24
    assert m.ops == ops                                             # refusals write nothing
    assert lib.hdc_boot_update_erase(u, B, 4096) == 0
    assert lib.hdc_boot_update_begin(u, B, len(good)) == 0x70      # erased range too short
    assert lib.hdc_boot_update_erase(u, B, len(good)) == 0
    assert lib.hdc_boot_update_begin(u, A, len(good)) == 0x31
    assert lib.hdc_boot_update_begin(u, B, 512) == 0x31            # no payload
    assert lib.hdc_boot_update_begin(u, B, 0x34001) == 0x31
    assert lib.hdc_boot_update_begin(u, B, len(good)) == 0
    assert lib.hdc_boot_update_begin(u, B, len(good)) == 0x22      # already open
    assert lib.hdc_boot_update_block(u, good, 0) == 0x13
    assert lib.hdc_boot_update_block(u, good[:3000], 3000) == 0
    assert lib.hdc_boot_update_end(u) == 0x24                      # truncated: stays open
    assert lib.hdc_boot_update_block(u, good[3000:], len(good) - 3000) == 0
    assert lib.hdc_boot_update_block(u, b"\0", 1) == 0x71          # more than announced
    assert lib.hdc_boot_update_end(u) == 0x24                      # ... and that aborted it
    assert m.read(A, 0x1000) == bytes(start[0][0xC000:0xD000])

    def refused(img: bytes, at_block: bool = True, size: int | None = None) -> int:
        bl = fresh()
        steps = bl.download(img) if size is None else None
        if size is not None:
            assert lib.hdc_boot_update_erase(bl.update, B, size) == 0
            assert lib.hdc_boot_update_begin(bl.update, B, size) == 0
            steps = [("block", lib.hdc_boot_update_block(bl.update, img, min(len(img), 2048)))]
        assert m.read(A, 0x34000) == bytes(start[0][0xC000:0xC000 + 0x34000])
        after = bootcore.Bootloader(boot, m, keyset)
        assert after.boot == 0 and not after.slots[1].candidate
        return steps[-1][1], bl.update.last_refusal

    other_key = sign(keyset, os.urandom(7000), 1, key=Ed25519PrivateKey.generate())
    assert refused(other_key) == (0x31, image.Reason.KEY)
    other_hw = sign(keyset, os.urandom(7000), 1, hardware_id=image.HW_STM32G474_REV1)
    assert refused(other_hw) == (0x31, image.Reason.HARDWARE)
    assert refused(sign(keyset, os.urandom(7000), 0)) == (0x31, image.Reason.LOAD_ADDRESS)
    tampered_header = bytearray(good)
    tampered_header[0x40] ^= 0x01
    assert refused(bytes(tampered_header)) == (0x31, image.Reason.SIGNATURE)
    tampered_payload = bytearray(good)
    tampered_payload[5000] ^= 0x01
    assert refused(bytes(tampered_payload)) == (0x72, image.Reason.HASH)
    assert refused(good, size=len(good) + 8) == (0x31, image.Reason.LENGTH)   # size != header's
    # and the good image goes in after all that
    bl = fresh()
    assert bootcore.ok(bl.download(good))
    st = boot.ffi.new("uint8_t *")
    assert lib.hdc_boot_update_check(bl.update, st) == 0 and st[0] == 0


def test_image_tool_command_line(tmp_path, keyset) -> None:
    from host.flash.image import main
    pem = tmp_path / "image.pem"
    keys.write_pair(keyset.image_keys[0], tmp_path, "image", None)
    payload = tmp_path / "app.bin"
    payload.write_bytes(os.urandom(3333))
    out = tmp_path / "drive.hdcimg"
    assert main(["sign", "--payload", str(payload), "--hardware-id", "0x4C780001", "--version",
                 "2.3.4", "--build", "5", "--key", str(pem), "--out", str(out)]) == 0
    imgs = image.read_images(out)
    assert sorted(imgs) == [0, 1]
    for slot, img in imgs.items():
        h = image.verify_image(img, public_keys=keyset.image_pubs, hardware_id=0x4C780001, slot=slot)
        assert h.version_code == 0x02030405 and img[512:] == payload.read_bytes()
    assert main(["verify", str(out), "--pub", str(tmp_path / "image.pub")]) == 0
    assert main(["show", str(out)]) == 0
    bad = bytearray(out.read_bytes())
    bad[-1] ^= 1
    (tmp_path / "bad.hdcimg").write_bytes(bad)
    assert main(["verify", str(tmp_path / "bad.hdcimg"), "--pub", str(tmp_path / "image.pub")]) == 1
    assert main(["verify", str(out), "--hardware-id", "0x47340001", "--pub",
                 str(tmp_path / "image.pub")]) == 1
    one = tmp_path / "b.img"
    assert main(["sign", "--payload", str(payload), "--hardware-id", "0x4C780001", "--version",
                 "2.3.4", "--slot", "B", "--key", str(pem), "--out", str(one)]) == 0
    assert list(image.read_images(one)) == [1]


def test_an_encrypted_key_needs_its_passphrase(tmp_path, monkeypatch) -> None:
    monkeypatch.setenv(keys.PASSPHRASE_ENV, "correct horse")
    key = Ed25519PrivateKey.generate()
    pem, pub = keys.write_pair(key, tmp_path, "service", b"correct horse")
    assert b"ENCRYPTED" in pem.read_bytes() and pub.read_bytes() == keys.public_raw(key)
    assert keys.public_raw(keys.load_private(pem)) == keys.public_raw(key)
    monkeypatch.setenv(keys.PASSPHRASE_ENV, "wrong")
    with pytest.raises(keys.KeyFileError, match="passphrase"):
        keys.load_private(pem)
    with pytest.raises(keys.KeyFileError, match="exists"):
        keys.write_pair(key, tmp_path, "service", None)
