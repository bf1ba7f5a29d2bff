"""The console's `flash IMAGE` command: update the drive's firmware over CAN.

The procedure is host/flash/flasher.py's (UDS on ISO-TP through udsoncan and can-isotp, on the
console's own bus and its DriveClient's notifier, so no frame is stolen from the console): a
progress bar while the blocks go, the drive's verification and install, the reboot, the new
version reported from the drive itself (DID F189), then, unless --no-confirm-wait, the wait
until the new image has confirmed itself (1000 taken SYNCs). It works with a drive that
answers nothing else: one in its bootloader after an interrupted update.
"""
from __future__ import annotations

import os
import shlex
from pathlib import Path
from typing import Any

from .flash import dids, image, keys, uds_link
from .flash.flasher import FlashError, Flasher
from .flash.progress import TextProgress

CONFIRM_TIMEOUT_S = 120.0
USAGE = "flash IMAGE [--no-confirm-wait] [--confirm-timeout S] [--service-key PEM]"


def _service_key(path: str | None) -> Any:
    chosen = Path(path) if path else Path(os.environ.get("HDC_SERVICE_KEY",
                                                          keys.DEV_KEYS / "service.pem"))
    return keys.load_private(chosen)


def _parse(line: str) -> tuple[Path, bool, float, str | None]:
    from .console import UsageError, _seconds
    try:
        args = shlex.split(line)
    except ValueError as e:
        raise UsageError(f"cannot read the arguments: {e}") from None
    wait, timeout, key = True, CONFIRM_TIMEOUT_S, None
    files: list[str] = []
    it = iter(args)
    for a in it:
        if a == "--no-confirm-wait":
            wait = False
        elif a in ("--confirm-timeout", "--service-key"):
            value = next(it, None)
            if value is None:
                raise UsageError(f"{a} needs a value: {USAGE}")
            if a == "--confirm-timeout":
                timeout = _seconds(value)
            else:
                key = value
        elif a.startswith("--"):
            raise UsageError(f"flash does not take {a}: {USAGE}")
        else:
            files.append(a)
    if len(files) != 1:
        raise UsageError(f"name one image file: {USAGE}")
    return Path(files[0]), wait, timeout, key


def do_flash(console: Any, line: str) -> None:
    """flash IMAGE [--no-confirm-wait] [--confirm-timeout S] [--service-key PEM]
    Update the drive's firmware over CAN with a signed image (a .hdcimg bundle: `make image`,
    `make native-images`). The drive must not be ARMED or RUNNING (disarm first). Its
    bootloader takes the image into the slot that is not running, checks the signature and
    the hash, installs it and reboots into it; the new image reports its version, then
    confirms itself after 1000 taken SYNCs (waited for unless --no-confirm-wait; without a
    cycle master it cannot confirm, and the next reset rolls back to the old image). Any
    refusal leaves the running image as it was. The unlock key is $HDC_SERVICE_KEY, else the
    development key (tools/keys/dev, NOT FOR PRODUCTION)."""
    path, wait, timeout, key_path = _parse(line)
    from hil.bench.loopback import LoopbackBench
    if isinstance(console.conn.bench, LoopbackBench):
        from .console import UsageError
        raise UsageError("the loopback bench's drive runs inside this console, with no "
                         "bootloader to take an image: start the console with `--interface "
                         "loopback --boot-flash FLASH_FILE` (hdc-boot on a flash file, as on a "
                         "board), or connect to a drive on a bus")
    images = image.read_images(path)
    service_key = _service_key(key_path)
    console.say(f"flashing {path} ({', '.join('slot ' + image.slot_name(s) for s in sorted(images))})")
    try:
        with uds_link.open_client(console.conn.bus, console.client.notifier, service_key=service_key) as client:
            flasher = Flasher(client, progress=TextProgress(console.stdout))
            before = flasher.identify()
            console.say(f"  drive: {before.version or '(bootloader, no image running)'}, "
                        f"{before.boot_state.state.name.lower().replace('_', ' ')}"
                        + (f" in slot {before.boot_state.running}" if before.boot_state.running else ""))
            result = flasher.update(images)
            console.say(f"  verified and installed in slot {result.slot}; rebooted "
                        f"({result.blocks} blocks, {result.bytes_sent:,} B, {result.seconds:.1f} s)")
            console.say(f"running {result.version_after} from slot {result.slot}, "
                        f"{result.state.state.name.lower().replace('_', ' ')}")
            if wait and result.state.state != dids.RunState.CONFIRMED:
                console.say("  waiting for the new image to confirm itself (1000 taken SYNCs) ...")
                state = flasher.await_confirmed(timeout)
                console.say(f"confirmed: {result.version_after} in slot {state.running}")
    except FlashError as e:
        console.failed = True
        console.say(f"flash failed at {e.step}: {e}")
        return
    try:
        console.client.check_table()      # the drive application is back on the bus
    except Exception as e:  # noqa: BLE001 - a report, not a step of the update
        console.say(f"  after the update, the parameter table check: {e}")
