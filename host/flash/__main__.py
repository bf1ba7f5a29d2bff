"""Flash a drive over CAN, for scripts: `python -m host.flash IMAGE --interface IF --channel CH`.

    python -m host.flash build/native/drive.hdcimg --interface socketcan --channel vcan0
    python -m host.flash build/stm32g474/drive.hdcimg --interface pcan --channel PCAN_USBBUS1
    python -m host.flash build/native/drive.hdcimg --bench drive_flash.bin   # no CAN needed

The update procedure of host/flash/flasher.py: the drive's bootloader receives the image for
its target slot, verifies and installs it, resets into it; this prints the version before and
after. --wait-confirmed S also waits until the new image confirmed itself (1000 taken SYNCs:
a cycle master must run on the bus). --isotp kernel uses the kernel's can-isotp socket instead
of python can-isotp (Linux with `modprobe can-isotp`; socketcan only). --bench FILE runs the
drive here, on this machine: hdc-boot on the flash file FILE (hil/bench/boot_bench.py; a
factory file from `python -m host.flash.factory`) with the plant node, so the whole update runs
without CAN hardware or vcan.

Exit status: 0 updated; 1 the drive refused or the update failed (the message says at which
step and why; the running image keeps running); 2 a bad argument, image or key file."""
from __future__ import annotations

import argparse
import os
import sys
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TextIO

import can

from . import image, keys, uds_link
from .flasher import FlashError, FlashResult, Flasher
from .progress import TextProgress


def service_key_path() -> Path:
    return Path(os.environ.get("HDC_SERVICE_KEY", keys.DEV_KEYS / "service.pem"))


@contextmanager
def bench_bus(flash_file: Path) -> Iterator[can.BusABC]:
    from hil.bench.boot_bench import BootBenchError, powered_drive
    with tempfile.TemporaryDirectory(prefix="hdc-flash-") as tmp:
        try:
            bench = powered_drive(flash_file, log=Path(tmp) / "boot.log")
        except BootBenchError as e:
            raise OSError(f"the bench's drive did not start: {e}") from e
        with bench:
            yield bench.connect()


def report(result: FlashResult, out: TextIO) -> None:
    state = result.state.state.name.lower().replace("_", " ")
    out.write(f"updated: {result.version_before or '(no image)'} -> {result.version_after} in "
              f"slot {result.slot}, {state}; {result.blocks} blocks, {result.bytes_sent} B in "
              f"{result.seconds:.1f} s\n")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m host.flash", description=__doc__.splitlines()[0])
    ap.add_argument("image", type=Path, help="signed image or bundle (.hdcimg)")
    ap.add_argument("--interface", default="socketcan", help="python-can interface")
    ap.add_argument("--channel", default="vcan0")
    ap.add_argument("--bitrate", type=int, default=1_000_000)
    ap.add_argument("--service-key", type=Path, default=None,
                    help="unlock key (default $HDC_SERVICE_KEY or the development key)")
    ap.add_argument("--wait-confirmed", type=float, metavar="S", default=None,
                    help="then wait up to S seconds until the new image confirmed itself")
    ap.add_argument("--isotp", choices=("python", "kernel"), default="python")
    ap.add_argument("--bench", type=Path, metavar="FLASH_FILE",
                    help="flash hdc-boot on this flash file, run here (no CAN needed)")
    args = ap.parse_args(argv)
    try:
        images = image.read_images(args.image)
        key = keys.load_private(args.service_key or service_key_path())
    except (image.ImageError, keys.KeyFileError, OSError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    progress = TextProgress(sys.stderr)
    try:
        if args.isotp == "kernel":
            if args.interface != "socketcan" or args.bench:
                print("error: --isotp kernel needs --interface socketcan", file=sys.stderr)
                return 2
            with uds_link.open_socket_client(args.channel, service_key=key) as client:
                result = Flasher(client, progress=progress).update(
                    images, wait_confirmed_s=args.wait_confirmed)
        else:
            if args.bench is not None:
                ctx = bench_bus(args.bench)
            else:
                ctx = _bus(args.interface, args.channel, args.bitrate)
            with ctx as bus, uds_link.open_client(bus, service_key=key) as client:
                result = Flasher(client, progress=progress).update(
                    images, wait_confirmed_s=args.wait_confirmed)
    except FlashError as e:
        print(f"flash failed: {e}", file=sys.stderr)
        return 1
    except (can.CanError, OSError) as e:   # the messages say which bus and what to check
        print(f"error: {e}", file=sys.stderr)
        return 2
    report(result, sys.stdout)
    return 0


@contextmanager
def _bus(interface: str, channel: str, bitrate: int) -> Iterator[can.BusABC]:
    from host.connection import ConnectionProblem, open_connection
    try:
        conn = open_connection(interface, channel, bitrate=bitrate)
    except ConnectionProblem as e:
        raise OSError(str(e)) from e
    try:
        yield conn.bus
    finally:
        conn.close()


if __name__ == "__main__":
    sys.exit(main())
