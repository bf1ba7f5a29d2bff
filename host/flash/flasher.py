"""The update procedure of the drive over UDS (docs/design/flash_over_can.md sections 3.3, 4):
udsoncan on can-isotp through host/flash/uds_link.py.

    read F189/FD00 of the running image -> DSC 02 (the application answers, then restarts
    into the bootloader's programming session) -> SecurityAccess 01 -> RoutineControl FF00
    erase of the target slot -> RequestDownload -> TransferData blocks (progress) ->
    RequestTransferExit (the drive verifies the payload hash, programs the header and the
    installed mark: the commit) -> RoutineControl FF01 check -> ECUReset -> the new image
    boots as a trial and reports F189 / FD00; optionally wait until it confirmed itself.

The drive picks the target (the slot that does not run the protected image, FD00) and the host
sends that slot's entry of the bundle. Before anything is written the host checks the image as
the drive will (format, hardware id F191, slot, length, key id against FD01, payload hash), so
a wrong file is refused here with a plain message; `preflight=False` sends it anyway (the
refusal tests do, to see the drive's own NRC).

Test hooks: `on_request(step)` is called before each step ("identify", "programming",
"unlock", "erase", "download", "transfer", "transfer_exit", "check", "reset", "await") and
before every retry of a wait (for the bootloader, for the new image, for its confirm); it may
raise to stop the update there. `on_block(index,
phase)` before ("before") and after ("after") the TransferData of block `index` (0-based), e.g.
to cut the power there. Each step is also a method, so a test can run a sequence of its own
(out-of-order counters, a truncated transfer).
"""
from __future__ import annotations

import hashlib
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from udsoncan import MemoryLocation
from udsoncan.client import Client
from udsoncan.exceptions import NegativeResponseException, TimeoutException, UnexpectedResponseException
from udsoncan.services import DiagnosticSessionControl, ECUReset

from . import dids, image

ERASE_ROUTINE = 0xFF00
CHECK_ROUTINE = 0xFF01
ALFID_32_32 = 0x44
PROGRAMMING_SESSION = DiagnosticSessionControl.Session.programmingSession
HARD_RESET = ECUReset.ResetType.hardReset
# While the drive restarts (application -> bootloader -> image: execs, or resets on a board) a
# request can land in the gap and go unanswered: each try waits this long, then asks again.
TRY_TIMEOUT_S = 1.0

# What an NRC means at a step of the update, and what to do about it.
_ADVICE: dict[tuple[str, int], str] = {
    ("programming", 0x22): "the drive is ARMED or RUNNING and will not leave it for a "
                           "diagnostic request: disarm it first (`disarm`, or `run stop`)",
    ("reset", 0x22): "the drive is ARMED or RUNNING: disarm it first",
    ("unlock", 0x35): "the drive refused the unlock key: use the service key whose public half "
                      "is in its bootloader (DID FD01 shows its fingerprint)",
    ("unlock", 0x36): "three wrong unlock keys: the drive waits 10 s before the next seed",
    ("erase", 0x33): "security access is locked: unlock first",
    ("download", 0x33): "security access is locked: unlock first",
    ("erase", 0x31): "the drive refused to erase that range: it is not the target slot",
    ("download", 0x31): "the drive refused the download range: not the target slot, or a size "
                        "that does not fit it",
    ("download", 0x70): "the target range was not erased before the download",
    ("transfer", 0x31): "the drive refused the image header: signed with another key, built for "
                        "another board or slot, or changed after signing",
    ("transfer", 0x73): "the drive expected another block counter",
    ("transfer", 0x71): "more data than the download announced",
    ("transfer_exit", 0x24): "the transfer is not complete: fewer bytes than announced arrived",
    ("transfer_exit", 0x72): "the payload read back from flash does not match the image's signed "
                             "hash: the image was changed or corrupted; nothing was installed",
}


class FlashError(RuntimeError):
    """A step of the update failed; .step, .nrc (None if it was no negative response)."""

    def __init__(self, step: str, message: str, nrc: int | None = None) -> None:
        super().__init__(message)
        self.step = step
        self.nrc = nrc


@dataclass(frozen=True)
class DriveIdentity:
    version: str               # F189 of what answers (32 NULs -> "" in the bootloader)
    hardware_id: int           # F191
    boot_state: dids.BootState  # FD00
    fingerprints: dids.KeyFingerprints  # FD01


@dataclass(frozen=True)
class FlashResult:
    version_before: str
    version_after: str
    slot: str                  # where the new image went and now runs
    state: dids.BootState      # FD00 after the reset (trial, or confirmed if waited for)
    blocks: int
    bytes_sent: int
    seconds: float             # from the first request to the new image answering

    @property
    def confirmed(self) -> bool:
        return self.state.state == dids.RunState.CONFIRMED


Progress = Callable[[int, int], None]          # (bytes sent, bytes total)
BlockHook = Callable[[int, str], None]         # (block index, "before" | "after")
RequestHook = Callable[[str], None]            # step name


def nrc_of(exc: BaseException) -> int | None:
    if isinstance(exc, NegativeResponseException):
        return int(exc.response.code)
    return None


class Flasher:
    """The update procedure on one udsoncan Client (uds_link.open_client)."""

    def __init__(self, client: Client, *, progress: Progress | None = None,
                 on_block: BlockHook | None = None, on_request: RequestHook | None = None,
                 attach_timeout_s: float = 60.0, poll_s: float = 0.2) -> None:
        self.client = client
        self.progress = progress
        self.on_block = on_block
        self.on_request = on_request
        self.attach_timeout_s = attach_timeout_s
        self.poll_s = poll_s
        # Generous fixed timing instead of the server's 50 ms P2: a VM under TCG answers late,
        # and a late answer is not a failure (the drive sends 0x78 for its long steps).
        client.set_config("use_server_timing", False)
        client.set_config("p2_timeout", 5.0)
        client.set_config("p2_star_timeout", 30.0)

    # ------------------------------------------------------------------ one request each
    def _step(self, step: str, call: Callable[[], Any]) -> Any:
        if self.on_request is not None:
            self.on_request(step)
        try:
            return call()
        except NegativeResponseException as e:
            code = int(e.response.code)
            advice = _ADVICE.get((step, code), e.response.code_name)
            raise FlashError(step, f"{step}: the drive answered NRC 0x{code:02X}: {advice}",
                             code) from e
        except (TimeoutException, UnexpectedResponseException) as e:
            raise FlashError(step, f"{step}: no valid answer from the drive ({e}): is it on this "
                             "bus and powered?") from e

    def identify(self) -> DriveIdentity:
        values = self._step("identify", lambda: self.client.read_data_by_identifier(
            [dids.SOFTWARE_VERSION, dids.HARDWARE_ID, dids.BOOT_STATE,
             dids.KEY_FINGERPRINTS])).service_data.values
        return DriveIdentity(values[dids.SOFTWARE_VERSION], values[dids.HARDWARE_ID],
                             values[dids.BOOT_STATE], values[dids.KEY_FINGERPRINTS])

    def _try(self, call: Callable[[], Any], timeout_s: float) -> Any:
        """call() with a short request timeout; None if the drive did not answer in time."""
        old = self.client.config["request_timeout"]
        self.client.set_config("request_timeout", timeout_s)
        try:
            return call()
        except TimeoutException:
            return None
        finally:
            self.client.set_config("request_timeout", old)

    def _until(self, step: str, what: str, probe: Callable[[], Any]) -> Any:
        """probe() until it returns something (a booting drive answers nothing, or still the
        old process); FlashError after attach_timeout_s (a hang guard, not a measurement).
        on_request(step) is called before every try. The first try waits poll_s: a request
        sent while the drive restarts is lost (and costs a try's timeout)."""
        deadline = time.monotonic() + self.attach_timeout_s
        while True:
            time.sleep(self.poll_s)
            if self.on_request is not None:
                self.on_request(step)
            got = probe()
            if got is not None:
                return got
            if time.monotonic() > deadline:
                raise FlashError("await", f"{what}: nothing after {self.attach_timeout_s:.0f} s: "
                                 "check that the drive runs hdc-boot (or its bootloader) and is on "
                                 "this bus")

    def boot_state(self, timeout_s: float = TRY_TIMEOUT_S) -> dids.BootState | None:
        r = self._try(lambda: self.client.read_data_by_identifier([dids.BOOT_STATE]), timeout_s)
        return None if r is None else r.service_data.values[dids.BOOT_STATE]

    def enter_programming(self) -> dids.BootState:
        """DSC 02: the application answers, then restarts into the bootloader (programming
        session); a drive already in its bootloader just changes session. Returns FD00 as the
        bootloader reports it."""
        self._step("programming", lambda: self.client.change_session(PROGRAMMING_SESSION))

        def in_bootloader() -> dids.BootState | None:
            st = self.boot_state()
            if st is None or st.running is not None:
                return None            # still the application, or nothing yet
            # the bootloader that answers is in its default session if it was (re)started
            # without --programming: ask again, idempotent
            self._try(lambda: self.client.change_session(PROGRAMMING_SESSION), TRY_TIMEOUT_S)
            return st
        return self._until("programming", "the bootloader after DSC 02", in_bootloader)

    def unlock(self) -> None:
        """SecurityAccess 01/02; waits out the bootloader's 1 s power-on delay (NRC 0x37)."""
        deadline = time.monotonic() + self.attach_timeout_s
        while True:
            try:
                self._step("unlock", lambda: self.client.unlock_security_access(1))
                return
            except FlashError as e:
                if e.nrc != 0x37 or time.monotonic() > deadline:
                    raise
                time.sleep(0.5)

    def erase(self, address: int, size: int) -> None:
        data = bytes([ALFID_32_32]) + address.to_bytes(4, "big") + size.to_bytes(4, "big")
        self._step("erase", lambda: self.client.start_routine(ERASE_ROUTINE, data=data))

    def request_download(self, address: int, size: int) -> int:
        """RequestDownload; the data bytes per TransferData block the drive accepts."""
        loc = MemoryLocation(address=address, memorysize=size, address_format=32,
                             memorysize_format=32)
        r = self._step("download", lambda: self.client.request_download(loc))
        max_length = int(r.service_data.max_length)
        if max_length < 3:
            raise FlashError("download", f"the drive accepts blocks of {max_length} bytes: no room "
                             "for data after the service id and the counter")
        return max_length - 2

    def transfer_block(self, counter: int, data: bytes) -> None:
        self._step("transfer", lambda: self.client.transfer_data(counter & 0xFF, data))

    def transfer(self, img: bytes, block_bytes: int) -> int:
        """Every block of img, counter 1, 2, ... wrapping 0xFF -> 0x00; returns the count."""
        total = len(img)
        blocks = (total + block_bytes - 1) // block_bytes
        for k in range(blocks):
            chunk = img[k * block_bytes:(k + 1) * block_bytes]
            if self.on_block is not None:
                self.on_block(k, "before")
            self.transfer_block((k + 1) & 0xFF, chunk)
            if self.on_block is not None:
                self.on_block(k, "after")
            if self.progress is not None:
                self.progress(min(total, (k + 1) * block_bytes), total)
        return blocks

    def transfer_exit(self) -> None:
        self._step("transfer_exit", lambda: self.client.request_transfer_exit())

    def check(self) -> int:
        """RoutineControl FF01: 0 if the target holds an installed candidate, else a reason."""
        r = self._step("check", lambda: self.client.start_routine(CHECK_ROUTINE))
        record = bytes(r.service_data.routine_status_record or b"")
        if not record:
            raise FlashError("check", "the check routine answered without a status byte")
        return record[0]

    def reset(self) -> None:
        self._step("reset", lambda: self.client.ecu_reset(HARD_RESET))

    def await_image(self, slot: str, version: str) -> tuple[str, dids.BootState]:
        """After the reset: the image in `slot` answers (F189, FD00)."""
        def running() -> tuple[str, dids.BootState] | None:
            r = self._try(lambda: self.client.read_data_by_identifier(
                [dids.SOFTWARE_VERSION, dids.BOOT_STATE]), TRY_TIMEOUT_S)
            if r is None:
                return None
            st = r.service_data.values[dids.BOOT_STATE]
            if st.running != slot:
                return None            # the bootloader still, or the old slot (it rolled back)
            return r.service_data.values[dids.SOFTWARE_VERSION], st
        return self._until("await", f"image {version!r} running from slot {slot}", running)

    def await_confirmed(self, timeout_s: float) -> dids.BootState:
        """FD00 until the running image confirmed itself (after 1000 taken SYNCs)."""
        deadline = time.monotonic() + timeout_s
        while True:
            if self.on_request is not None:
                self.on_request("await")
            st = self.boot_state()
            if st is not None and st.state == dids.RunState.CONFIRMED:
                return st
            if time.monotonic() > deadline:
                raise FlashError("await", f"the new image did not confirm itself within "
                                 f"{timeout_s:.0f} s: it confirms after 1000 taken SYNCs, so "
                                 "the drive needs a cycle master (the plant or the bench) on "
                                 "the bus; until then the next reset rolls back")
            time.sleep(self.poll_s)

    # ------------------------------------------------------------------ the whole update
    def preflight(self, img: bytes, drive: DriveIdentity, slot: int) -> image.Header:
        """The drive's own checks, on the host, before anything is written."""
        try:
            h = image.parse_header(img)
            if h.magic != image.MAGIC:
                raise image.ImageError(image.Reason.MAGIC, "not a signed image (no \"HDCI\")")
            if h.hardware_id != drive.hardware_id:
                raise image.ImageError(image.Reason.HARDWARE,
                                       f"the image is for hardware 0x{h.hardware_id:08X}, the "
                                       f"drive is 0x{drive.hardware_id:08X}")
            if h.load_address != image.load_address(slot):
                raise image.ImageError(image.Reason.LOAD_ADDRESS,
                                       f"the image is linked for another slot than "
                                       f"{image.slot_name(slot)}")
            key_fp = h.key_id.to_bytes(4, "little").hex()
            if not drive.fingerprints.image.startswith(key_fp):
                raise image.ImageError(image.Reason.KEY,
                                       f"the image is signed with key id {key_fp}, the drive "
                                       f"trusts {drive.fingerprints.image[:8]}: sign it with the "
                                       "drive's image key")
            _verify_payload(img, h)
        except image.ImageError as e:
            raise FlashError("preflight", f"not sent: {e}") from e
        return h

    @staticmethod
    def _for_target(images: dict[int, bytes], drive: DriveIdentity) -> bytes:
        target = drive.boot_state.target or "A"
        if "AB".index(target) not in images:
            raise FlashError("preflight", f"the drive's target is slot {target}, the file has no "
                             "image for it: use the bundle (.hdcimg) of both slots")
        return images["AB".index(target)]

    def update(self, images: dict[int, bytes], *, preflight: bool = True,
               wait_confirmed_s: float | None = None) -> FlashResult:
        t0 = time.monotonic()
        before = self.identify()
        if preflight:                      # a wrong file is refused before the drive stops
            self.preflight(self._for_target(images, before), before,
                           "AB".index(before.boot_state.target or "A"))
        self.enter_programming()
        drive = self.identify()            # the bootloader's view: its target slot
        target = drive.boot_state.target
        if target is None:
            raise FlashError("identify", "the bootloader names no target slot (FD00)")
        slot = "AB".index(target)
        img = self._for_target(images, drive)
        if preflight:
            self.preflight(img, drive, slot)
        h = image.parse_header(img)
        base = drive.boot_state.target_base
        self.unlock()
        self.erase(base, len(img))
        block_bytes = self.request_download(base, len(img))
        blocks = self.transfer(img, block_bytes)
        self.transfer_exit()
        status = self.check()
        if status != 0:
            raise FlashError("check", f"the drive's check of slot {target} says "
                             f"{image.Reason(status).name}: not installed")
        self.reset()
        version, state = self.await_image(target, h.version_string)
        if wait_confirmed_s is not None:
            state = self.await_confirmed(wait_confirmed_s)
        return FlashResult(before.version, version, target, state, blocks, len(img),
                           time.monotonic() - t0)


def _verify_payload(img: bytes, h: image.Header) -> None:
    payload = img[image.AREA:]
    if len(payload) != h.payload_length:
        raise image.ImageError(image.Reason.LENGTH, f"{len(payload)} payload bytes, the header "
                               f"says {h.payload_length}: the file is truncated or padded")
    if hashlib.sha256(payload).digest() != h.payload_sha256:
        raise image.ImageError(image.Reason.HASH, "the payload's SHA-256 differs from the "
                               "signed header's: the file was changed after signing")
