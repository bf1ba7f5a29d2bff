"""The native drive's first flash: what openocd's `factory.hex` is to the STM32 board.

A 512 KiB flash file (the STM32G474 map, hdc-boot's --flash) erased to 0xFF, with one signed
image in a slot, its *installed* mark (install sequence 1) and, unless told otherwise, its
*confirmed* mark: a drive as it leaves the factory, which boots that image and flashes the
other slot over CAN from then on (`hdcon flash IMAGE`).

    python -m host.flash.factory build/native/drive.hdcimg --out drive_flash.bin [--slot A]
        [--sequence 1] [--unconfirmed] [--pub KEY.pub ...]

The image is verified first (signature with the given public keys, by default the development
key; hardware id of the native drive; its slot's load address), so a factory file never holds
an image hdc-boot would refuse. The file is written whole or not at all (a temporary file,
then a rename)."""
from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from . import image, keys

# the native drive as `make native-images` signs it: what a new flash file starts from
NATIVE_IMAGE = Path(__file__).resolve().parents[2] / "build" / "native" / "drive.hdcimg"
FLASH_BASE = 0x08000000
FLASH_BYTES = 0x80000            # 512 KiB: 256 pages of 2 KiB, as hdc-boot opens it
PAGE_BYTES = 2048


def slot_offset(slot: int) -> int:
    """Offset of a slot's header area in the flash file."""
    return image.SLOT_BASES[slot] - FLASH_BASE


def factory_flash(img: bytes, *, slot: int = 0, sequence: int = 1, confirmed: bool = True,
                  public_keys: list[bytes] | None = None,
                  hardware_id: int = image.HW_LINUX_X86_64) -> bytearray:
    """The flash file's bytes with `img` (one slot's image) installed in `slot`; raises
    image.ImageError if the bootloader would refuse the image there."""
    image.verify_image(img, public_keys=public_keys or [keys.read_public(keys.DEV_KEYS / "image.pub")],
                       hardware_id=hardware_id, slot=slot)
    flash = bytearray(b"\xff" * FLASH_BYTES)
    base = slot_offset(slot)
    flash[base:base + len(img)] = img
    flash[base + image.MARK_INSTALLED:base + image.MARK_INSTALLED + 8] = image.installed_mark(sequence)
    if confirmed:
        flash[base + image.MARK_CONFIRMED:base + image.MARK_CONFIRMED + 8] = image.CONFIRMED_VALUE
    return flash


def write_flash_file(path: Path, data: bytes) -> None:
    """Whole or not at all: path.new, fsync, rename (hdc-boot refuses a file of another size)."""
    tmp = path.with_name(path.name + ".new")
    with open(tmp, "wb") as f:
        f.write(data)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def image_for_slot(path: Path, slot: int) -> bytes:
    """The image for `slot` from a bundle (.hdcimg) or a single-slot image file."""
    images = image.read_images(path)
    if slot not in images:
        raise image.ImageError(image.Reason.LOAD_ADDRESS,
                               f"{path} has no image for slot {image.slot_name(slot)} "
                               f"(it has {', '.join(image.slot_name(s) for s in sorted(images))})")
    return images[slot]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m host.flash.factory",
                                 description="Write the native drive's factory flash file.")
    ap.add_argument("image", type=Path, help="a signed image or bundle (.hdcimg)")
    ap.add_argument("--out", type=Path, required=True, help="the flash file to write")
    ap.add_argument("--slot", default="A", help="A (default) or B")
    ap.add_argument("--sequence", type=int, default=1, help="install sequence (default 1)")
    ap.add_argument("--unconfirmed", action="store_true",
                    help="leave the confirmed mark erased: the first boot is a trial")
    ap.add_argument("--pub", type=Path, action="append",
                    help="public image key(s) to verify with (default: the development key)")
    args = ap.parse_args(argv)
    try:
        slot = image.slot_index(args.slot)
        img = image_for_slot(args.image, slot)
        pubs = [keys.read_public(p) for p in args.pub] if args.pub else None
        data = factory_flash(img, slot=slot, sequence=args.sequence,
                             confirmed=not args.unconfirmed, public_keys=pubs)
        write_flash_file(args.out, bytes(data))
    except image.ImageError as e:
        print(f"refused ({e.reason.name}): {e}", file=sys.stderr)
        return 1
    except (keys.KeyFileError, ValueError, OSError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    h = image.parse_header(img)
    print(f"{args.out}: slot {image.slot_name(slot)} = {h.version_string!r} "
          f"({h.payload_length} B), installed #{args.sequence}"
          f"{'' if args.unconfirmed else ', confirmed'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
