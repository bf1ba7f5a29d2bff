"""Acceptance 3 at process level: images the drive must not take are refused with the UDS
negative response code that fits, and the running image keeps running. hdc-drive N runs from
slot A under hdc-boot on the boot bench; each case enters programming from it, unlocks, erases
the target (B), sends what the case sends, checks the NRC (and the reason in FD00), then an
ECU reset must bring N back (F189).

    one payload byte changed            RequestTransferExit   0x72 (hash read back != header)
    one signed header byte changed      first TransferData    0x31 (signature)
    signed with another key             first TransferData    0x31 (key id unknown)
    built for another board (STM32 id)  first TransferData    0x31 (hardware id)
    transfer stopped half-way           RequestTransferExit   0x24 (not complete)
    block counter 1, then 3             TransferData          0x73, the download stays open
"""
from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from cryptography.hazmat.primitives.asymmetric.ed25519 import Ed25519PrivateKey

from host.flash import image, keys
from host.flash.flasher import Flasher

from .process_bench import (DRIVE_ARGS, BootBench, FlashError, await_application, client_for,
                            flasher_for, images, write_factory)

OLD = "1.0.0+drive"
HW_STM32 = 0x47340001


def _payload(img: bytes) -> bytes:
    return img[image.AREA:]


def tampered_payload(img: bytes) -> bytes:
    b = bytearray(img)
    b[image.AREA + len(_payload(img)) // 2] ^= 0x01
    return bytes(b)


def tampered_header(img: bytes) -> bytes:
    b = bytearray(img)
    b[0x40] ^= 0x01                     # a byte of the signed version string
    return bytes(b)


def other_key(img: bytes) -> bytes:
    return image.sign_image(_payload(img), key=Ed25519PrivateKey.generate(),
                            hardware_id=image.HW_LINUX_X86_64, slot="B", version="1.1.0",
                            version_string="1.1.0+rogue")


def other_board(img: bytes) -> bytes:
    return image.sign_image(_payload(img), key=keys.load_private(keys.DEV_KEYS / "image.pem"),
                            hardware_id=HW_STM32, slot="B", version="1.1.0",
                            version_string="1.1.0+stm32")


def send_all(f: Flasher, img: bytes, block: int) -> None:
    f.transfer(img, block)
    f.transfer_exit()


def send_half(f: Flasher, img: bytes, block: int) -> None:
    blocks = (len(img) + block - 1) // block
    f.transfer(img[:(blocks // 2) * block], block)
    f.transfer_exit()


def send_out_of_order(f: Flasher, img: bytes, block: int) -> None:
    f.transfer_block(1, img[:block])
    f.transfer_block(3, img[2 * block:3 * block])      # block 2 skipped


CASES: dict[str, tuple[Callable[[bytes], bytes], Callable[[Flasher, bytes, int], None], str, int,
                       image.Reason | None]] = {
    "payload-byte-changed": (tampered_payload, send_all, "transfer_exit", 0x72, image.Reason.HASH),
    "header-byte-changed": (tampered_header, send_all, "transfer", 0x31, image.Reason.SIGNATURE),
    "another-key": (other_key, send_all, "transfer", 0x31, image.Reason.KEY),
    "another-board": (other_board, send_all, "transfer", 0x31, image.Reason.HARDWARE),
    "truncated": (lambda i: i, send_half, "transfer_exit", 0x24, None),
    "out-of-order-block": (lambda i: i, send_out_of_order, "transfer", 0x73, None),
}


@pytest.fixture(scope="module")
def new_image() -> bytes:
    return images("drive_n1")[1]            # the image for slot B, the target of a drive on A


@pytest.mark.parametrize("case", list(CASES))
def test_a_bad_image_is_refused_with_its_nrc_and_the_old_image_runs_on(
        case: str, new_image: bytes, tmp_path: Path) -> None:
    make, send, step, nrc, reason = CASES[case]
    bad = make(new_image)
    flash = tmp_path / "flash.bin"
    write_factory(flash, "drive_n")
    with BootBench(flash, log=tmp_path / "boot.log", image_args=DRIVE_ARGS) as bench:
        bench.power_on()
        with client_for(bench) as client:
            assert await_application(client)[0] == OLD
            f = flasher_for(client, bench)
            state = f.enter_programming()
            assert state.target == "B"
            f.unlock()
            f.erase(state.target_base, len(bad))
            block = f.request_download(state.target_base, len(bad))
            with pytest.raises(FlashError) as refused:
                send(f, bad, block)
            assert (refused.value.step, refused.value.nrc) == (step, nrc), str(refused.value)
            after = f.boot_state()
            assert after is not None and after.running is None      # still the bootloader
            if reason is not None:
                assert after.last_refusal == reason
            if case == "out-of-order-block":
                f.transfer_block(2, bad[block:2 * block])           # the expected one: taken
            assert f.check() != 0                                   # nothing installed in B
            f.reset()
            version, running = await_application(client)
            assert (version, running.running) == (OLD, "A")
        decision = bench.decide()
        assert (decision["boot"], decision["slots"]["B"]["candidate"]) == ("A", False)


def _arm_once_the_plant_runs(drive: Any, timeout_s: float = 120.0) -> None:
    """ARM, again until it is taken: the drive refuses ARM until the plant node's joint frames
    reach it (two that agree, issue 17), and on a loaded machine the plant node starts later
    than this test; timeout_s only guards against a hang."""
    from host.drive_client import DriveError
    deadline = time.monotonic() + timeout_s
    while True:
        drive.command("ARM")
        try:
            drive.wait_state("ARMED", timeout=2.0)
            return
        except DriveError:
            if time.monotonic() > deadline:
                raise


def test_an_armed_drive_refuses_to_leave_for_a_diagnostic_request(tmp_path: Path) -> None:
    """DSC 02 and ECUReset are refused 0x22 while the drive is ARMED (or RUNNING): it stays
    in its state and process; once disarmed, DSC 02 takes it to the bootloader."""
    from host.drive_client import DriveClient
    flash = tmp_path / "flash.bin"
    write_factory(flash, "drive_n")
    with BootBench(flash, log=tmp_path / "boot.log", image_args=DRIVE_ARGS) as bench:
        pid = bench.power_on()
        bench.start_plant()
        drive = DriveClient(bench.connect(), timeout=5.0)
        try:
            with client_for(bench) as client:
                assert await_application(client)[0] == OLD
                _arm_once_the_plant_runs(drive)
                f = flasher_for(client, bench)
                for step, call in (("programming", f.enter_programming), ("reset", f.reset)):
                    with pytest.raises(FlashError) as refused:
                        call()
                    assert (refused.value.step, refused.value.nrc) == (step, 0x22)
                drive.wait_status(5.0)
                assert drive.state() == "ARMED" and bench.pid == pid
                assert "hdc-boot: programming session" not in bench.log_text()
                drive.command("DISARM")
                assert drive.wait_state("IDLE", timeout=30.0) == "IDLE"
                assert f.enter_programming().running is None        # now it goes
                f.reset()
                assert await_application(client)[0] == OLD
        finally:
            drive.close()
