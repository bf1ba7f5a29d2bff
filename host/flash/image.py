"""Signed application images for the bootloader, and the bundle that carries one per slot.

    python -m host.flash.image sign --payload BIN --hardware-id 0x4C780001 --version 1.5.0
        [--build N] [--version-string S] [--slot A|B|both] [--linked] [--key PEM] --out FILE
    python -m host.flash.image show FILE
    python -m host.flash.image verify FILE [--pub PUB ...] [--hardware-id ID]

An image is a 512-byte header area followed by the payload; the layout is the C side's
(firmware/boot/boot_image.h, docs/design/flash_over_can.md section 2), all integers
little-endian. The 128 signed bytes carry magic "HDCI", format 1, area size 512, hardware id,
flags, load address (slot base + 0x200), payload length, version code, key id, the payload's
SHA-256, a 32-byte version string and 32 reserved zero bytes; the Ed25519 signature of them
follows at 0x080; the rest of the area (including the marks the bootloader writes) is 0xFF.

A bundle (`.hdcimg` with --slot both) is "HDCB", format u16 = 1, count u16, then per entry
slot u32 (0 = A, 1 = B), offset u32 (from the file's start), length u32, then the images.
The host reads the drive's target slot (DID FD00) and sends that slot's image.

The key defaults to $HDC_IMAGE_KEY, else the committed development key tools/keys/dev/image.pem
(NOT FOR PRODUCTION). Verification runs in the bootloader's order: magic/format, hardware id,
load address, length, key id, signature, payload hash.
"""
from __future__ import annotations

import argparse
import binascii
import hashlib
import os
import re
import struct
import sys
from dataclasses import dataclass, field, replace
from enum import IntEnum
from pathlib import Path

from cryptography.exceptions import InvalidSignature
from cryptography.hazmat.primitives.asymmetric.ed25519 import Ed25519PrivateKey, Ed25519PublicKey

from . import keys

MAGIC = 0x49434448                  # "HDCI"
FORMAT = 1
AREA = 512                          # header area: header, signature, marks
SIGNED = 128
HEADER = 192                        # signed bytes + signature: what the bootloader programs
SIGNATURE_OFFSET = 0x80
VERSION_BYTES = 32
RESERVED_BYTES = 32
FLAG_SLOT_LINKED = 1
MAGIC_TOLERANCE_BITS = 4

SLOT_BASES = {0: 0x0800C000, 1: 0x08040000}
SLOT_BYTES = 0x34000
PAYLOAD_MAX = SLOT_BYTES - AREA     # 212,480

MARK_INSTALLED, MARK_TRIED, MARK_CONFIRMED = 0x1C0, 0x1C8, 0x1D0
TRIED_VALUE = b"TRIEDIMG"
CONFIRMED_VALUE = b"CONFIRMD"

HW_STM32G474_REV1 = 0x47340001
HW_LINUX_X86_64 = 0x4C780001

BUNDLE_MAGIC = b"HDCB"
BUNDLE_FORMAT = 1

_FIELDS = struct.Struct("<IHHIIIIII32s32s32s")   # bytes 0x000-0x07F
assert _FIELDS.size == SIGNED


class Reason(IntEnum):
    """Why an image is refused: the values of hdc_boot_reason (boot_image.h)."""
    OK = 0
    EMPTY = 1
    MAGIC = 2
    FORMAT = 3
    HARDWARE = 4
    LOAD_ADDRESS = 5
    LENGTH = 6
    KEY = 7
    SIGNATURE = 8
    HASH = 9
    ECC = 10
    IO = 11
    NOT_INSTALLED = 12


class ImageError(Exception):
    """An image the bootloader would refuse; .reason says why (a Reason)."""

    def __init__(self, reason: Reason, message: str) -> None:
        super().__init__(message)
        self.reason = reason


def slot_index(slot: str | int) -> int:
    if isinstance(slot, int) and slot in SLOT_BASES:
        return slot
    s = str(slot).upper()
    if s in ("A", "0"):
        return 0
    if s in ("B", "1"):
        return 1
    raise ValueError(f"slot {slot!r}: use A or B")


def slot_name(index: int) -> str:
    return "AB"[index]


def load_address(slot: str | int) -> int:
    return SLOT_BASES[slot_index(slot)] + AREA


def version_code(version: str, build: int = 0) -> int:
    """major<<24 | minor<<16 | patch<<8 | build, from "MAJOR.MINOR.PATCH" (each 0..255)."""
    m = re.fullmatch(r"(\d+)\.(\d+)\.(\d+)(?:[+-].*)?", version)
    if m is None:
        raise ValueError(f"version {version!r}: write MAJOR.MINOR.PATCH, e.g. 1.5.0")
    parts = [int(p) for p in m.groups()] + [build]
    if any(not 0 <= p <= 255 for p in parts):
        raise ValueError(f"version {version!r} build {build}: each part must be 0..255")
    return parts[0] << 24 | parts[1] << 16 | parts[2] << 8 | parts[3]


def version_text(code: int) -> str:
    return f"{code >> 24}.{code >> 16 & 0xFF}.{code >> 8 & 0xFF}+b{code & 0xFF}"


@dataclass(frozen=True)
class Header:
    """The header fields, as hdc_boot_header holds them."""
    hardware_id: int
    load_address: int
    payload_length: int
    version_code: int
    key_id: int
    payload_sha256: bytes
    version: bytes = b"\x00" * VERSION_BYTES
    flags: int = 0
    reserved: bytes = b"\x00" * RESERVED_BYTES
    signature: bytes = b"\x00" * 64
    magic: int = MAGIC
    format: int = FORMAT
    area_size: int = AREA

    @property
    def version_string(self) -> str:
        return self.version.rstrip(b"\x00").decode("ascii", "replace")

    @property
    def slot(self) -> int | None:
        for i, base in SLOT_BASES.items():
            if self.load_address == base + AREA:
                return i
        return None

    def signed_bytes(self) -> bytes:
        return _FIELDS.pack(self.magic, self.format, self.area_size, self.hardware_id,
                            self.flags, self.load_address, self.payload_length,
                            self.version_code, self.key_id, self.payload_sha256,
                            self.version, self.reserved)

    def pack(self) -> bytes:
        """The 512-byte header area as the image file holds it (marks erased)."""
        return (self.signed_bytes() + self.signature).ljust(AREA, b"\xff")


def parse_header(data: bytes) -> Header:
    """The fields of an image's first 192 bytes, whatever they hold (no checks)."""
    if len(data) < HEADER:
        raise ImageError(Reason.LENGTH, f"{len(data)} bytes: an image header needs {HEADER}")
    (magic, fmt, area, hw, flags, load, length, vcode, kid, sha, ver,
     reserved) = _FIELDS.unpack_from(data, 0)
    return Header(hardware_id=hw, load_address=load, payload_length=length, version_code=vcode,
                  key_id=kid, payload_sha256=sha, version=ver, flags=flags, reserved=reserved,
                  signature=bytes(data[SIGNATURE_OFFSET:SIGNATURE_OFFSET + 64]), magic=magic,
                  format=fmt, area_size=area)


def sign_image(payload: bytes, *, key: Ed25519PrivateKey, hardware_id: int, slot: str | int,
               version: str, build: int = 0, version_string: str | None = None,
               linked: bool = False) -> bytes:
    """A complete image (header area + payload) for one slot, signed with key."""
    if not 0 < len(payload) <= PAYLOAD_MAX:
        raise ImageError(Reason.LENGTH, f"payload of {len(payload)} bytes: it must be 1.."
                         f"{PAYLOAD_MAX} to fit a slot")
    text = (version_string if version_string is not None else version).encode("ascii")
    if len(text) > VERSION_BYTES:
        raise ValueError(f"version string {text!r} is longer than {VERSION_BYTES} bytes")
    header = Header(hardware_id=hardware_id, load_address=load_address(slot),
                    payload_length=len(payload), version_code=version_code(version, build),
                    key_id=keys.key_id(keys.public_raw(key)),
                    payload_sha256=hashlib.sha256(payload).digest(),
                    version=text.ljust(VERSION_BYTES, b"\x00"),
                    flags=FLAG_SLOT_LINKED if linked else 0)
    header = replace(header, signature=key.sign(header.signed_bytes()))
    return header.pack() + payload


def check_header(data: bytes, *, public_keys: list[bytes], hardware_id: int | None = None,
                 slot: str | int | None = None) -> Header:
    """The header checks of the bootloader, in its order; raises ImageError."""
    h = parse_header(data)
    if h.magic != MAGIC:
        near = bin(h.magic ^ MAGIC).count("1") <= MAGIC_TOLERANCE_BITS
        raise ImageError(Reason.MAGIC if near else Reason.EMPTY,
                         f"magic 0x{h.magic:08x}: not an image (expected \"HDCI\")")
    if (h.format != FORMAT or h.area_size != AREA or h.flags & ~FLAG_SLOT_LINKED
            or any(h.reserved)):
        raise ImageError(Reason.FORMAT, f"header format {h.format}, area {h.area_size}, flags "
                         f"0x{h.flags:x}: not format 1 of this bootloader")
    if hardware_id is not None and h.hardware_id != hardware_id:
        raise ImageError(Reason.HARDWARE, f"image for hardware 0x{h.hardware_id:08x}, this "
                         f"drive is 0x{hardware_id:08x}: build the image for this board")
    if slot is not None and h.load_address != load_address(slot):
        raise ImageError(Reason.LOAD_ADDRESS, f"image loads at 0x{h.load_address:08x}, slot "
                         f"{slot_name(slot_index(slot))} needs 0x{load_address(slot):08x}: "
                         f"send the bundle entry for that slot")
    if h.slot is None:
        raise ImageError(Reason.LOAD_ADDRESS, f"load address 0x{h.load_address:08x} is no slot's")
    if not 0 < h.payload_length <= PAYLOAD_MAX:
        raise ImageError(Reason.LENGTH, f"payload length {h.payload_length} does not fit a slot")
    by_id = {keys.key_id(k): k for k in public_keys}
    if h.key_id not in by_id:
        raise ImageError(Reason.KEY, f"signed with key id 0x{h.key_id:08x}, which none of the "
                         f"given public keys has: sign with the drive's image key")
    try:
        Ed25519PublicKey.from_public_bytes(by_id[h.key_id]).verify(h.signature, h.signed_bytes())
    except InvalidSignature:
        raise ImageError(Reason.SIGNATURE, "the header's signature does not verify: the "
                         "header was changed after signing") from None
    return h


def verify_image(image: bytes, *, public_keys: list[bytes], hardware_id: int | None = None,
                 slot: str | int | None = None) -> Header:
    """Everything the bootloader checks, the payload hash last; raises ImageError."""
    h = check_header(image, public_keys=public_keys, hardware_id=hardware_id, slot=slot)
    payload = image[AREA:]
    if len(payload) != h.payload_length:
        raise ImageError(Reason.LENGTH, f"{len(payload)} payload bytes, the header says "
                         f"{h.payload_length}: the file is truncated or padded")
    if hashlib.sha256(payload).digest() != h.payload_sha256:
        raise ImageError(Reason.HASH, "the payload's SHA-256 differs from the header's: the "
                         "payload was changed after signing")
    return h


def installed_mark(sequence: int) -> bytes:
    """The 8 bytes the bootloader writes at 0x1C0 when it commits an install."""
    six = b"IN" + struct.pack("<I", sequence & 0xFFFFFFFF)
    return six + struct.pack("<H", binascii.crc_hqx(six, 0xFFFF))


def pack_bundle(images: dict[int, bytes]) -> bytes:
    """A bundle of one image per slot index (0 = A, 1 = B)."""
    order = sorted(images)
    offset = 8 + 12 * len(order)
    table, body = b"", b""
    for slot in order:
        table += struct.pack("<III", slot, offset + len(body), len(images[slot]))
        body += images[slot]
    return BUNDLE_MAGIC + struct.pack("<HH", BUNDLE_FORMAT, len(order)) + table + body


def unpack_bundle(data: bytes) -> dict[int, bytes]:
    if data[:4] != BUNDLE_MAGIC or len(data) < 8:
        raise ImageError(Reason.FORMAT, "not a bundle (no \"HDCB\")")
    fmt, count = struct.unpack_from("<HH", data, 4)
    if fmt != BUNDLE_FORMAT or len(data) < 8 + 12 * count:
        raise ImageError(Reason.FORMAT, f"bundle format {fmt} with {count} entries: not ours")
    out: dict[int, bytes] = {}
    for i in range(count):
        slot, off, length = struct.unpack_from("<III", data, 8 + 12 * i)
        if slot not in SLOT_BASES or slot in out or off + length > len(data):
            raise ImageError(Reason.FORMAT, f"bundle entry {i} (slot {slot}, {off}+{length}) "
                             f"is not inside the file or repeats a slot")
        out[slot] = data[off:off + length]
    return out


def read_images(path: Path) -> dict[int, bytes]:
    """The image per slot in a bundle or a single image file."""
    data = Path(path).read_bytes()
    if data[:4] == BUNDLE_MAGIC:
        return unpack_bundle(data)
    h = parse_header(data)
    if h.slot is None:
        raise ImageError(Reason.LOAD_ADDRESS, f"{path}: load address 0x{h.load_address:08x} "
                         f"is no slot's")
    return {h.slot: data}


def default_key_path() -> Path:
    return Path(os.environ.get("HDC_IMAGE_KEY", keys.DEV_KEYS / "image.pem"))


def describe(h: Header) -> str:
    slot = slot_name(h.slot) if h.slot is not None else "none"
    return (f"  version {h.version_string!r} (code 0x{h.version_code:08x}, {version_text(h.version_code)})\n"
            f"  hardware id 0x{h.hardware_id:08x}, slot {slot} (load 0x{h.load_address:08x}), "
            f"flags 0x{h.flags:x}\n"
            f"  payload {h.payload_length} B, sha256 {h.payload_sha256.hex()}\n"
            f"  key id 0x{h.key_id:08x}")


def _int(text: str) -> int:
    return int(text, 0)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m host.flash.image",
                                 description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    s = sub.add_parser("sign", help="sign a payload into an image or a bundle")
    s.add_argument("--payload", type=Path, required=True)
    s.add_argument("--payload-b", type=Path, help="slot B's payload, if it differs (--slot both)")
    s.add_argument("--hardware-id", type=_int, required=True)
    s.add_argument("--version", required=True, help="MAJOR.MINOR.PATCH")
    s.add_argument("--build", type=int, default=0)
    s.add_argument("--version-string", help="up to 32 ASCII bytes (default: --version)")
    s.add_argument("--slot", default="both", help="A, B or both (a bundle)")
    s.add_argument("--linked", action="store_true", help="set flag bit 0: linked for the slot")
    s.add_argument("--key", type=Path, default=None, help="private key (default $HDC_IMAGE_KEY "
                   "or tools/keys/dev/image.pem)")
    s.add_argument("--out", type=Path, required=True)
    sh = sub.add_parser("show", help="print the header fields of an image or bundle")
    sh.add_argument("file", type=Path)
    v = sub.add_parser("verify", help="check an image or bundle as the bootloader would")
    v.add_argument("file", type=Path)
    v.add_argument("--pub", type=Path, action="append", help="public key(s) (default: dev key)")
    v.add_argument("--hardware-id", type=_int)
    args = ap.parse_args(argv)
    try:
        if args.cmd == "sign":
            key = keys.load_private(args.key or default_key_path())
            slots = [0, 1] if args.slot.lower() == "both" else [slot_index(args.slot)]
            payloads = {0: args.payload.read_bytes(),
                        1: (args.payload_b or args.payload).read_bytes()}
            images = {i: sign_image(payloads[i], key=key, hardware_id=args.hardware_id, slot=i,
                                    version=args.version, build=args.build,
                                    version_string=args.version_string, linked=args.linked)
                      for i in slots}
            out = pack_bundle(images) if len(slots) > 1 else images[slots[0]]
            args.out.write_bytes(out)
            print(f"{args.out}: {len(out)} B, slot(s) {', '.join(slot_name(i) for i in slots)}")
        elif args.cmd == "show":
            for slot, img in sorted(read_images(args.file).items()):
                print(f"slot {slot_name(slot)}: {len(img)} B")
                print(describe(parse_header(img)))
        else:
            pubs = [keys.read_public(p) for p in (args.pub or [keys.DEV_KEYS / "image.pub"])]
            for slot, img in sorted(read_images(args.file).items()):
                h = verify_image(img, public_keys=pubs, hardware_id=args.hardware_id, slot=slot)
                print(f"slot {slot_name(slot)}: OK, {h.version_string!r}, {h.payload_length} B")
    except ImageError as e:
        print(f"refused ({e.reason.name}): {e}", file=sys.stderr)
        return 1
    except (keys.KeyFileError, ValueError, OSError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
