"""The bootloader's UDS server (firmware/boot/uds_server.c + boot_uds.c) in-process, wired to
the real core (boot_update, boot_security, boot_image) on the 512 KiB RAM flash, driven by
udsoncan over python can-isotp on a python-can virtual bus: every row of the design's table
4.4 (docs/design/flash_over_can.md), the acceptance refusals, and the session, security,
block counter and functional rules of section 4.2.

After each refusal a reset (a new power-on of the core on the same flash) must boot the old
image and the bootloader's F189 must still name it."""
from __future__ import annotations

import os
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any

import can
import pytest
import udsoncan
from cryptography.hazmat.primitives.asymmetric.ed25519 import Ed25519PrivateKey
from udsoncan import MemoryLocation
from udsoncan.client import Client
from udsoncan.connections import PythonIsoTpConnection

from host.flash import dids, image, security

from . import bootcore
from .uds_pump import (FramePump, Logged, expect_silence, new_channel, raw_request, refusal_code,
                       uds_tester)

ERASE, CHECK = 0xFF00, 0xFF01
SLOT_A, SLOT_B = bootcore.SLOT_BASE[0], bootcore.SLOT_BASE[1]
BOOT_VERSION = b"hdc-boot 1.0.0 test"
SERIAL = bytes(range(0xA0, 0xAC))
OLD, NEW = "1.0.0", "1.1.0"


@dataclass
class Drive:
    """One power-on of the bootloader: the core's decision on the medium and its UDS server."""
    boot: bootcore.BootLib
    medium: bootcore.RamArray
    ks: bootcore.KeySet
    programming: bool = True
    now: int = 0
    rng_ok: bool = True
    resets: list[int] = field(default_factory=list)      # log length when the reset hook ran
    timeouts: int = 0
    log_len: Callable[[], int] = lambda: 0

    def __post_init__(self) -> None:
        ffi, lib = self.boot.ffi, self.boot.lib
        self.core = bootcore.Bootloader(self.boot, self.medium, self.ks)
        assert self.core.ready
        self._random = ffi.callback("bool(void *, uint8_t *, uint32_t)", self._fill_random)
        self._reset = ffi.callback("void(void *)", lambda _ctx: self.resets.append(self.log_len()))
        self._timeout = ffi.callback("void(void *)", self._on_timeout)
        cfg = ffi.new("hdc_boot_uds_config *")
        cfg.port.random, cfg.port.reset, cfg.port.session_timeout = self._random, self._reset, self._timeout
        cfg.update = self.core.update
        cfg.boot_cfg = self.ks.config
        cfg.decision = self.core.decision[0]
        ffi.memmove(cfg.slots, self.core.slots, ffi.sizeof("hdc_boot_slot_info") * 2)
        cfg.programming = self.programming
        ffi.memmove(cfg.boot_version, BOOT_VERSION, len(BOOT_VERSION))
        ffi.memmove(cfg.serial, SERIAL, len(SERIAL))
        self.cfg = cfg
        self.bu = ffi.new("hdc_boot_uds *")
        assert lib.hdc_boot_uds_init(self.bu, cfg, self.now)

    def _fill_random(self, _ctx: Any, dst: Any, n: int) -> bool:
        if not self.rng_ok:
            return False
        self.boot.ffi.memmove(dst, os.urandom(n), n)
        return True

    def _on_timeout(self, _ctx: Any) -> None:
        self.timeouts += 1

    def receive(self, frame: Any, now: int) -> None:
        self.boot.lib.hdc_boot_uds_receive(self.bu, frame, now)

    def poll(self, now: int) -> None:
        self.boot.lib.hdc_boot_uds_poll(self.bu, now)

    def pop(self, now: int, out: Any) -> bool:
        return bool(self.boot.lib.hdc_boot_uds_pop_frame(self.bu, now, out))

    @property
    def session(self) -> int:
        return int(self.boot.lib.hdc_boot_uds_session(self.bu))

    @property
    def server(self) -> Any:
        return self.bu.server


@dataclass
class Bench:
    drive: Drive
    pump: FramePump
    client: Client
    conn: PythonIsoTpConnection
    ks: bootcore.KeySet
    channel: str

    def nrc(self, fn: Callable[[], Any]) -> int:
        return refusal_code(fn)


@contextmanager
def bench(boot: bootcore.BootLib, medium: bootcore.RamArray, ks: bootcore.KeySet, *,
          programming: bool = True, settle_ms: int = 1000,
          service_key: Ed25519PrivateKey | None = None) -> Iterator[Bench]:
    """A drive in its bootloader and a udsoncan tester; the power-on delay of security access
    (1 s) has passed unless settle_ms says otherwise."""
    channel = new_channel()
    drive = Drive(boot, medium, ks, programming=programming)
    bus = can.Bus(interface="virtual", channel=channel)
    pump = FramePump(boot.ffi, bus, drive.receive, drive.poll, drive.pop)
    drive.log_len = lambda: len(pump.log)
    pump.start()
    try:
        pump.advance(settle_ms)
        with uds_tester(channel, service_key or ks.service_key) as (client, conn):
            yield Bench(drive, pump, client, conn, ks, channel)
    finally:
        pump.stop()
        bus.shutdown()


# ---- the flash every test starts from: slot A confirmed with version OLD ----

@pytest.fixture(scope="module")
def factory_flash(boot: bootcore.BootLib, keyset: bootcore.KeySet) -> tuple[bytes, bytes]:
    medium = bootcore.RamArray(boot)
    bootcore.factory(boot, medium, keyset, payload(1), version=OLD)
    return medium.snapshot()


@pytest.fixture
def medium(boot: bootcore.BootLib, factory_flash: tuple[bytes, bytes]) -> bootcore.RamArray:
    m = bootcore.RamArray(boot)
    m.restore(factory_flash)
    return m


def payload(seed: int, n: int = 9000) -> bytes:
    return bytes((i * 7 + seed * 13 + (i >> 8)) & 0xFF for i in range(n))


def new_image(ks: bootcore.KeySet, slot: int = 1, version: str = NEW, n: int = 9000, **kw: Any) -> bytes:
    return bootcore.sign(ks, payload(2, n), slot, version, **kw)


# ---- the update steps, as a flasher does them ----

def unlock(b: Bench) -> None:
    b.client.change_session(udsoncan.services.DiagnosticSessionControl.Session.programmingSession)
    b.client.unlock_security_access(1)


def erase(b: Bench, address: int, size: int) -> Any:
    return b.client.start_routine(ERASE, data=bytes([0x44]) + address.to_bytes(4, "big") + size.to_bytes(4, "big"))


def request_download(b: Bench, address: int, size: int) -> Any:
    return b.client.request_download(MemoryLocation(address, size, address_format=32, memorysize_format=32))


def open_download(b: Bench, size: int, address: int = SLOT_B) -> None:
    """Unlocked, the slot erased and a download of `size` bytes to it announced."""
    unlock(b)
    erase(b, address, size)
    request_download(b, address, size)


def blocks(img: bytes, size: int = bootcore.BLOCK) -> list[bytes]:
    return [img[i:i + size] for i in range(0, len(img), size)]


def send_blocks(b: Bench, parts: list[bytes], first_counter: int = 1) -> None:
    for i, part in enumerate(parts):
        b.client.transfer_data((first_counter + i) & 0xFF, part)


def update(b: Bench, img: bytes, address: int = SLOT_B) -> None:
    open_download(b, len(img), address)
    send_blocks(b, blocks(img))
    b.client.request_transfer_exit()


def read(b: Bench, did: int) -> Any:
    return b.client.read_data_by_identifier([did]).service_data.values[did]


def slot_bytes(medium: bootcore.RamArray, slot: int) -> bytes:
    return medium.read(bootcore.SLOT_BASE[slot], bootcore.SLOT_BYTES)


def after_reset_boots_old(boot: bootcore.BootLib, medium: bootcore.RamArray,
                          ks: bootcore.KeySet) -> None:
    """The next power-on boots slot A, the old image, and the bootloader reports its version."""
    core = bootcore.Bootloader(boot, medium, ks)
    assert core.boot == 0 and core.decision.rule == boot.lib.HDC_BOOT_RULE_CONFIRMED
    with bench(boot, medium, ks, programming=True) as b:
        assert read(b, dids.SOFTWARE_VERSION) == OLD


# ============ the acceptance refusals (issue 16) ============

def test_a_full_update_installs_the_image_and_the_next_boot_tries_it(boot, medium, keyset) -> None:
    img = new_image(keyset)
    old_a = slot_bytes(medium, 0)
    with bench(boot, medium, keyset) as b:
        update(b, img)
        status = b.client.start_routine(CHECK).service_data.routine_status_record
        assert status == bytes([0])
        state = read(b, dids.BOOT_STATE)
        assert state.target == "B" and state.slot("B").installed and state.slot("B").cls == dids.SlotClass.VALID
        assert state.slot("B").version_code == image.version_code(NEW)
        assert state.slot("B").sequence == state.slot("A").sequence + 1
        b.client.ecu_reset(1)
        b.pump.wait_until(lambda: b.drive.resets != [], "the reset hook")
        answered = [f for f in b.pump.log[:b.drive.resets[0]] if f.from_drive and f.data[1:3] == bytes([0x51, 0x01])]
        assert answered, "the reset ran before its positive answer had left"
    assert slot_bytes(medium, 0) == old_a
    core = bootcore.Bootloader(boot, medium, keyset)
    assert core.boot == 1 and core.decision.rule == boot.lib.HDC_BOOT_RULE_TRIAL


def test_tampered_payload_is_refused_0x72_at_transfer_exit(boot, medium, keyset) -> None:
    img = bytearray(new_image(keyset))
    img[bootcore.BLOCK + 100] ^= 0x01           # one payload byte, after signing
    with bench(boot, medium, keyset) as b:
        open_download(b, len(img))
        send_blocks(b, blocks(bytes(img)))
        assert b.nrc(b.client.request_transfer_exit) == 0x72
        assert read(b, dids.BOOT_STATE).last_refusal == image.Reason.HASH
    after_reset_boots_old(boot, medium, keyset)


@pytest.mark.parametrize("what", ["another key", "another hardware id", "signed header byte",
                                  "the other slot", "length"])
def test_a_foreign_or_forged_header_is_refused_0x31_at_the_first_block(boot, medium, keyset, what) -> None:
    if what == "another key":
        img = new_image(keyset, key=Ed25519PrivateKey.generate())
    elif what == "another hardware id":
        img = new_image(keyset, hardware_id=image.HW_STM32G474_REV1)
    elif what == "signed header byte":
        raw = bytearray(new_image(keyset))
        raw[0x40] ^= 0x20                        # the version string, inside the signed 128 B
        img = bytes(raw)
    elif what == "the other slot":
        img = new_image(keyset, slot=0)          # linked for A, sent to B
    else:
        img = new_image(keyset)
    size = len(img) + (bootcore.BLOCK if what == "length" else 0)
    with bench(boot, medium, keyset) as b:
        open_download(b, size)
        assert b.nrc(lambda: b.client.transfer_data(1, img[:bootcore.BLOCK])) == 0x31
        # the download is over: nothing more is taken
        assert b.nrc(lambda: b.client.transfer_data(2, img[bootcore.BLOCK:2 * bootcore.BLOCK])) == 0x24
        assert b.nrc(b.client.request_transfer_exit) == 0x24
    after_reset_boots_old(boot, medium, keyset)


def test_a_truncated_transfer_is_refused_0x24_and_the_download_stays_open(boot, medium, keyset) -> None:
    img = new_image(keyset)
    parts = blocks(img)
    with bench(boot, medium, keyset) as b:
        open_download(b, len(img))
        send_blocks(b, parts[:2])
        assert b.nrc(b.client.request_transfer_exit) == 0x24
        send_blocks(b, parts[2:], first_counter=3)
        b.client.request_transfer_exit()
    core = bootcore.Bootloader(boot, medium, keyset)
    assert core.boot == 1   # completed after all


def test_a_truncated_transfer_never_installs(boot, medium, keyset) -> None:
    img = new_image(keyset)
    with bench(boot, medium, keyset) as b:
        open_download(b, len(img))
        send_blocks(b, blocks(img)[:2])
        assert b.nrc(b.client.request_transfer_exit) == 0x24
        b.client.ecu_reset(1)
    after_reset_boots_old(boot, medium, keyset)


def test_an_out_of_order_block_is_refused_0x73_and_the_download_stays_open(boot, medium, keyset) -> None:
    img = new_image(keyset)
    parts = blocks(img)
    with bench(boot, medium, keyset) as b:
        open_download(b, len(img))
        assert b.nrc(lambda: b.client.transfer_data(0, parts[0])) == 0x73   # counters start at 1
        assert b.nrc(lambda: b.client.transfer_data(2, parts[0])) == 0x73
        b.client.transfer_data(1, parts[0])
        assert b.nrc(lambda: b.client.transfer_data(3, parts[2])) == 0x73
        send_blocks(b, parts[1:], first_counter=2)
        b.client.request_transfer_exit()
    assert bootcore.Bootloader(boot, medium, keyset).boot == 1


def test_without_the_unlock_erase_and_download_are_refused_0x33(boot, medium, keyset) -> None:
    img = new_image(keyset)
    before = medium.ops
    with bench(boot, medium, keyset) as b:
        assert b.drive.session == 2
        assert b.nrc(lambda: erase(b, SLOT_B, len(img))) == 0x33
        assert b.nrc(lambda: request_download(b, SLOT_B, len(img))) == 0x33
        assert b.nrc(lambda: b.client.transfer_data(1, img[:100])) == 0x24
    assert medium.ops == before
    after_reset_boots_old(boot, medium, keyset)


def test_a_repeated_block_is_answered_positively_without_a_second_write(boot, medium, keyset) -> None:
    """The tester lost the answer to block 2 and sends it again: the same counter is taken
    for a retry, not written twice (which would overflow the announced size or the hash)."""
    img = new_image(keyset)
    parts = blocks(img)
    with bench(boot, medium, keyset) as b:
        open_download(b, len(img))
        send_blocks(b, parts[:2])
        programs = medium.rf.programs
        received = b.drive.core.update.received
        b.pump.drop_next_answer = 1                        # the answer to block 3 is lost
        b.conn.send(bytes([0x36, 3]) + parts[2])
        b.pump.wait_until(lambda: b.pump.drop_next_answer == 0, "the lost answer")
        assert b.conn.wait_frame(timeout=0.05, exception=False) is None
        written = medium.rf.programs
        assert b.drive.core.update.received == received + len(parts[2])
        b.client.transfer_data(3, parts[2])                   # the retry: positive
        b.client.transfer_data(3, parts[2])                   # and again
        assert medium.rf.programs == written and written > programs
        assert b.drive.core.update.received == received + len(parts[2])
        send_blocks(b, parts[3:], first_counter=4)
        b.client.request_transfer_exit()
    assert bootcore.Bootloader(boot, medium, keyset).boot == 1


def test_the_block_counter_wraps_from_0xff_to_0x00(boot, medium, keyset) -> None:
    img = new_image(keyset, n=60000)
    parts = blocks(img, 200)                                   # 303 blocks
    assert len(parts) > 256
    with bench(boot, medium, keyset) as b:
        open_download(b, len(img))
        send_blocks(b, parts[:255])                            # counters 1..255
        assert b.nrc(lambda: b.client.transfer_data(1, parts[255])) == 0x73   # not 0x01 after 0xFF
        b.client.transfer_data(0x00, parts[255])
        send_blocks(b, parts[256:], first_counter=1)
        b.client.request_transfer_exit()
    assert bootcore.Bootloader(boot, medium, keyset).boot == 1


# ============ the other rows of table 4.4 ============

@pytest.mark.parametrize("session", [1, 3])
def test_programming_services_outside_the_programming_session_are_0x7f(boot, medium, keyset, session) -> None:
    with bench(boot, medium, keyset, programming=False) as b:
        if session == 3:
            b.client.change_session(3)
        assert b.drive.session == session
        for req in (b"\x27\x01", b"\x31\x01\xff\x00\x44" + bytes(8), b"\x34\x00\x44" + bytes(8),
                    b"\x36\x01\x00", b"\x37"):
            assert raw_request(b.conn, req) == bytes([0x7F, req[0], 0x7F])


def test_sequence_errors_are_0x24(boot, medium, keyset) -> None:
    with bench(boot, medium, keyset) as b:
        assert b.nrc(lambda: b.client.transfer_data(1, b"x")) == 0x24       # before RequestDownload
        assert b.nrc(b.client.request_transfer_exit) == 0x24                 # no download
        assert b.nrc(lambda: b.client.send_key(2, bytes(64))) == 0x24        # no seed


def test_more_data_than_announced_is_0x71_and_ends_the_download(boot, medium, keyset) -> None:
    img = new_image(keyset)
    parts = blocks(img)
    with bench(boot, medium, keyset) as b:
        open_download(b, len(img))
        send_blocks(b, parts)
        assert b.nrc(lambda: b.client.transfer_data(len(parts) + 1, b"\x00" * 16)) == 0x71
        assert b.nrc(b.client.request_transfer_exit) == 0x24
    after_reset_boots_old(boot, medium, keyset)


def test_a_download_into_a_range_not_erased_is_0x70(boot, medium, keyset) -> None:
    img = new_image(keyset)
    with bench(boot, medium, keyset) as b:
        unlock(b)
        assert b.nrc(lambda: request_download(b, SLOT_B, len(img))) == 0x70
        erase(b, SLOT_B, len(img))
        request_download(b, SLOT_B, len(img))
        send_blocks(b, blocks(img)[:2])
        b.client.change_session(2)          # ends the download (and relocks)
        b.client.unlock_security_access(1)
        # blocks were programmed since the erase: erase again first
        assert b.nrc(lambda: request_download(b, SLOT_B, len(img))) == 0x70


@pytest.mark.parametrize("address,size", [
    (SLOT_A, 4096),                          # the protected (running) slot
    (0x08000000, 2048),                      # the bootloader
    (0x0807E000, 2048),                      # the parameter store
    (SLOT_B + bootcore.SLOT_BYTES - 2048, 4096),   # runs past the target slot
])
def test_erase_or_download_outside_the_target_is_0x31(boot, medium, keyset, address, size) -> None:
    before = medium.snapshot()
    with bench(boot, medium, keyset) as b:
        unlock(b)
        assert b.nrc(lambda: erase(b, address, size)) == 0x31
        assert b.nrc(lambda: request_download(b, address, size)) == 0x31
    assert medium.snapshot() == before


def test_an_alfid_other_than_0x44_or_a_data_format_is_0x31(boot, medium, keyset) -> None:
    with bench(boot, medium, keyset) as b:
        unlock(b)
        assert raw_request(b.conn, b"\x31\x01\xff\x00\x24" + bytes(8)) == b"\x7f\x31\x31"
        assert raw_request(b.conn, b"\x34\x00\x24" + SLOT_B.to_bytes(4, "big") + (4096).to_bytes(2, "big")) \
            == b"\x7f\x34\x31"
        assert raw_request(b.conn, b"\x34\x11\x44" + SLOT_B.to_bytes(4, "big") + (4096).to_bytes(4, "big")) \
            == b"\x7f\x34\x31"


def test_flash_errors_are_0x72(boot, medium, keyset) -> None:
    img = new_image(keyset)
    with bench(boot, medium, keyset) as b:
        unlock(b)
        medium.cut_after(0)                                   # the erase's first op fails
        assert b.nrc(lambda: erase(b, SLOT_B, len(img))) == 0x72
        state = read(b, dids.BOOT_STATE)
        assert state.slot("B").cls == dids.SlotClass.DAMAGED
        medium.power_back()
        erase(b, SLOT_B, len(img))
        request_download(b, SLOT_B, len(img))
        b.client.transfer_data(1, img[:bootcore.BLOCK])      # the header area stays in RAM
        medium.cut_after(0)                                   # payload programming fails
        assert b.nrc(lambda: b.client.transfer_data(2, img[bootcore.BLOCK:2 * bootcore.BLOCK])) == 0x72
        medium.power_back()
    after_reset_boots_old(boot, medium, keyset)


def test_wrong_keys_0x35_then_0x36_then_10_s_of_0x37(boot, medium, keyset) -> None:
    thief = Ed25519PrivateKey.generate()
    with bench(boot, medium, keyset, service_key=thief) as b:
        assert b.nrc(lambda: b.client.unlock_security_access(1)) == 0x35
        assert b.nrc(lambda: b.client.unlock_security_access(1)) == 0x35
        assert b.nrc(lambda: b.client.unlock_security_access(1)) == 0x36
        assert b.nrc(lambda: b.client.request_seed(1)) == 0x37
        for _ in range(2):                                   # TesterPresent keeps S3 (5 s) off
            b.pump.advance(4000)
            b.client.tester_present()
        b.pump.advance(1999)
        assert b.nrc(lambda: b.client.request_seed(1)) == 0x37   # 9,999 ms after the 3rd key
        b.pump.advance(1)
        seed = b.client.request_seed(1).service_data.seed
        b.client.send_key(2, security.unlock_key(keyset.service_key, 1, seed))
        assert b.drive.server.unlocked


def test_a_key_recorded_for_an_earlier_seed_is_refused(boot, medium, keyset) -> None:
    with bench(boot, medium, keyset) as b:
        old_seed = b.client.request_seed(1).service_data.seed
        old_key = security.unlock_key(keyset.service_key, 1, old_seed)
        b.client.send_key(2, old_key)
        b.client.change_session(2)                           # relocked
        seed = b.client.request_seed(1).service_data.seed
        assert seed != old_seed and len(seed) == 32
        assert b.nrc(lambda: b.client.send_key(2, old_key)) == 0x35
        assert not b.drive.server.unlocked
        assert b.nrc(lambda: b.client.send_key(2, old_key)) == 0x24   # one key per seed


def test_no_seed_during_the_first_second_after_power_on(boot, medium, keyset) -> None:
    with bench(boot, medium, keyset, settle_ms=0) as b:
        assert b.nrc(lambda: b.client.request_seed(1)) == 0x37
        b.pump.advance(999)
        assert b.nrc(lambda: b.client.request_seed(1)) == 0x37
        b.pump.advance(1)
        assert len(b.client.request_seed(1).service_data.seed) == 32


def test_a_failed_rng_gives_no_seed_0x22(boot, medium, keyset) -> None:
    with bench(boot, medium, keyset) as b:
        b.drive.rng_ok = False
        assert b.nrc(lambda: b.client.request_seed(1)) == 0x22
        b.drive.rng_ok = True
        assert b.nrc(lambda: b.client.send_key(2, bytes(64))) == 0x24


def test_the_seed_binds_uid_and_hardware_id_and_an_unlocked_server_sends_zeros(boot, medium, keyset) -> None:
    with bench(boot, medium, keyset) as b:
        seed = b.client.request_seed(1).service_data.seed
        assert seed[16:28] == SERIAL and seed[28:32] == keyset.hardware_id.to_bytes(4, "big")
        b.client.send_key(2, security.unlock_key(keyset.service_key, 1, seed))
        assert b.client.request_seed(1).service_data.seed == bytes(32)
        b.client.unlock_security_access(1)                  # udsoncan sees zeros: no key sent
        assert b.drive.server.unlocked


@pytest.mark.parametrize("req,nrc", [
    (b"\x22\x12\x34", 0x31),                  # unknown DID
    (b"\x23\x44" + bytes(8), 0x11),           # ReadMemoryByAddress: not a service here
    (b"\x85\x01", 0x11),                      # ControlDTCSetting
    (b"\x10\x04", 0x12), (b"\x11\x02", 0x12), (b"\x3e\x01", 0x12), (b"\x27\x03", 0x12),
    (b"\x31\x02\xff\x00", 0x12), (b"\x31\x03\xff\x00", 0x12),
    (b"\x31\x01\x12\x34", 0x31),              # unknown routine
    (b"\x10", 0x13), (b"\x10\x02\x00", 0x13), (b"\x11\x01\x00", 0x13), (b"\x3e\x00\x00", 0x13),
    (b"\x22\xf1", 0x13), (b"\x22\xf1\x89\xf1", 0x13), (b"\x22" + b"\xf1\x89" * 9, 0x13),
    (b"\x27\x01\x00", 0x13), (b"\x27\x02", 0x13), (b"\x31\x01\xff", 0x13), (b"\x36", 0x13),
    (b"\x34\x00\x44" + bytes(7), 0x13),
])
def test_unknown_or_malformed_requests(boot, medium, keyset, req, nrc) -> None:
    with bench(boot, medium, keyset) as b:
        assert raw_request(b.conn, req) == bytes([0x7F, req[0], nrc])


def test_check_routine_reports_the_targets_classification(boot, medium, keyset) -> None:
    img = new_image(keyset)
    with bench(boot, medium, keyset) as b:
        b.client.change_session(2)
        assert b.client.start_routine(CHECK).service_data.routine_status_record == bytes([image.Reason.EMPTY])
        open_download(b, len(img))
        send_blocks(b, blocks(img))
        b.client.request_transfer_exit()
        assert b.client.start_routine(CHECK).service_data.routine_status_record == bytes([0])


# ============ sessions, timing, functional addressing, DIDs ============

def test_the_session_answer_carries_p2_and_p2_star(boot, medium, keyset) -> None:
    with bench(boot, medium, keyset, programming=False) as b:
        for s in (3, 2, 1):
            r = b.client.change_session(s)
            assert r.service_data.session_echo == s
            assert r.service_data.p2_server_max == pytest.approx(0.050)
            assert r.service_data.p2_star_server_max == pytest.approx(5.0)
            assert read(b, dids.ACTIVE_SESSION) == s


def test_s3_returns_to_default_relocks_and_aborts_the_download(boot, medium, keyset) -> None:
    img = new_image(keyset)
    with bench(boot, medium, keyset) as b:
        open_download(b, len(img))
        send_blocks(b, blocks(img)[:2])
        b.pump.advance(4999)
        assert b.drive.session == 2 and b.drive.timeouts == 0
        b.pump.advance(1)
        assert b.drive.session == 1 and b.drive.timeouts == 1
        assert not b.drive.server.unlocked and not b.drive.server.download_open
        assert b.nrc(lambda: b.client.transfer_data(3, img[:10])) == 0x7F
        unlock(b)
        assert b.nrc(lambda: b.client.transfer_data(3, img[:10])) == 0x24
    after_reset_boots_old(boot, medium, keyset)


def test_requests_and_tester_present_keep_the_session(boot, medium, keyset) -> None:
    with bench(boot, medium, keyset) as b:
        b.client.tester_present()                            # 1 s after power-on: S3 from here
        for _ in range(3):
            b.pump.advance(4000)
            b.client.tester_present()
        b.pump.advance(4000)
        expect_silence(b.conn, b"\x3e\x80", b.pump)       # no answer, but still a request
        b.pump.advance(4000)
        assert b.drive.session == 2 and b.drive.timeouts == 0
        b.pump.advance(1000)
        assert b.drive.session == 1 and b.drive.timeouts == 1


def test_every_session_change_relocks(boot, medium, keyset) -> None:
    with bench(boot, medium, keyset) as b:
        unlock(b)
        b.client.change_session(2)
        assert b.nrc(lambda: erase(b, SLOT_B, 4096)) == 0x33


def test_suppressed_positive_answers(boot, medium, keyset) -> None:
    with bench(boot, medium, keyset) as b:
        expect_silence(b.conn, b"\x3e\x80", b.pump)
        expect_silence(b.conn, b"\x10\x83", b.pump)
        b.pump.wait_until(lambda: b.drive.session == 3, "the suppressed session change")
        expect_silence(b.conn, b"\x11\x81", b.pump)
        b.pump.wait_until(lambda: len(b.drive.resets) == 1, "the reset without an answer")
        # a suppress bit does not suppress a negative answer
        assert raw_request(b.conn, b"\x10\x84") == b"\x7f\x10\x12"


@pytest.fixture
def functional_bench(boot, medium, keyset) -> Iterator[tuple[Bench, can.BusABC]]:
    with bench(boot, medium, keyset) as b:
        bus = can.Bus(interface="virtual", channel=b.channel)
        try:
            yield b, bus
        finally:
            bus.shutdown()


def functional(b: Bench, bus: can.BusABC, payload: bytes) -> list[Logged]:
    """Send a functional single frame on 0x7DF; return the drive's frames that followed."""
    before = len(b.pump.log)
    bus.send(can.Message(arbitration_id=0x7DF, data=bytes([len(payload)]) + payload + bytes(7 - len(payload)),
                         is_extended_id=False))
    b.pump.wait_until(lambda: any(f.id == 0x7DF for f in b.pump.log[before:]), "the functional request")
    with b.pump.lock:
        return [f for f in b.pump.log[before:] if f.from_drive]


def test_functional_requests(functional_bench) -> None:
    b, bus = functional_bench
    answer = functional(b, bus, b"\x22\xf1\x86")             # RDBI is served
    assert answer and answer[0].data[:5] == bytes([0x04, 0x62, 0xF1, 0x86, 0x02])
    assert functional(b, bus, b"\x3e\x00")[0].data[:3] == bytes([0x02, 0x7E, 0x00])
    assert functional(b, bus, b"\x3e\x80") == []              # suppressed
    assert functional(b, bus, b"\x22\x12\x34") == []          # 0x31 is not sent to a functional request
    assert functional(b, bus, b"\x10\x04") == []              # nor 0x12
    assert functional(b, bus, b"\x85\x01") == []              # nor 0x11
    assert functional(b, bus, b"\x11\x01") == []              # ECUReset is not a functional service
    assert functional(b, bus, b"\x27\x01") == []
    assert b.drive.resets == []
    answer = functional(b, bus, b"\x10\x03\x00")               # other NRCs are sent: 0x13
    assert answer[0].data[:4] == bytes([0x03, 0x7F, 0x10, 0x13])
    answer = functional(b, bus, b"\x10\x03")                   # DSC is served
    assert answer[0].data[:3] == bytes([0x06, 0x50, 0x03]) and b.drive.session == 3


def test_long_operations_answer_0x78_first(boot, medium, keyset) -> None:
    img = new_image(keyset)
    with bench(boot, medium, keyset) as b:
        unlock(b)
        b.pump.clear_log()
        erase(b, SLOT_B, len(img))
        request_download(b, SLOT_B, len(img))
        send_blocks(b, blocks(img))
        b.client.request_transfer_exit()
        b.client.start_routine(CHECK)
        answers = [f.data for f in b.pump.drive_frames() if f.data[0] >> 4 in (0, 1)]
    pending = [a[1:4] for a in answers if a[1:4] in (b"\x7f\x31\x78", b"\x7f\x36\x78", b"\x7f\x37\x78")]
    assert pending == [b"\x7f\x31\x78", b"\x7f\x36\x78", b"\x7f\x37\x78", b"\x7f\x31\x78"]
    firsts = [a[1] for a in answers]
    # each 0x78 comes right before its final answer; only the first TransferData had one
    assert firsts.count(0x76) == len(blocks(img))
    i = answers.index(next(a for a in answers if a[1:4] == b"\x7f\x36\x78"))
    assert answers[i + 1][1:3] == b"\x76\x01"


def test_several_dids_in_one_request(boot, medium, keyset) -> None:
    with bench(boot, medium, keyset) as b:
        wanted = [dids.BOOT_VERSION, dids.ACTIVE_SESSION, dids.SOFTWARE_VERSION, dids.HARDWARE_ID,
                  dids.SERIAL_NUMBER, dids.BOOT_STATE, dids.KEY_FINGERPRINTS]
        values = b.client.read_data_by_identifier(wanted).service_data.values
        assert values[dids.BOOT_VERSION] == BOOT_VERSION.decode()
        assert values[dids.ACTIVE_SESSION] == 2
        assert values[dids.SOFTWARE_VERSION] == OLD
        assert values[dids.HARDWARE_ID] == keyset.hardware_id
        assert values[dids.SERIAL_NUMBER] == SERIAL
        state = values[dids.BOOT_STATE]
        assert state.running is None and state.state == dids.RunState.PROGRAMMING
        assert state.target == "B" and state.target_base == SLOT_B
        assert state.slot("A").confirmed and state.slot("A").version_code == image.version_code(OLD)
        assert state.slot("B").cls == dids.SlotClass.EMPTY
        fp = values[dids.KEY_FINGERPRINTS]
        from host.flash import keys
        assert fp.image == keys.fingerprint(keyset.image_pubs[0])
        assert fp.service == keys.fingerprint(keys.public_raw(keyset.service_key))
        # an unknown DID among known ones is left out
        answer = raw_request(b.conn, b"\x22\xf1\x86\x12\x34\xf1\x91")
        assert answer == b"\x62\xf1\x86\x02\xf1\x91" + keyset.hardware_id.to_bytes(4, "big")


def test_the_bootloader_entered_without_request_says_no_image_when_there_is_none(boot, keyset) -> None:
    medium = bootcore.RamArray(boot)
    with bench(boot, medium, keyset, programming=False) as b:
        state = read(b, dids.BOOT_STATE)
        assert state.state == dids.RunState.NO_IMAGE and state.target == "A"
        assert read(b, dids.SOFTWARE_VERSION) == ""


# ============ the host side (host/flash/uds_link.py, security.py, dids.py) on this server ============

def test_a_notifier_that_already_reads_the_bus_shares_it_with_the_uds_client(boot, medium, keyset) -> None:
    """host/drive_client.py keeps a can.Notifier on its bus: the UDS client must then read
    through it (NotifierBasedCanStack), and the other listeners still see every frame."""
    from host.flash import uds_link
    channel = new_channel()
    drive = Drive(boot, medium, keyset)
    dbus = can.Bus(interface="virtual", channel=channel)
    pump = FramePump(boot.ffi, dbus, drive.receive, drive.poll, drive.pop).start()
    bus = can.Bus(interface="virtual", channel=channel)
    seen: list[can.Message] = []
    notifier = can.Notifier(bus, [seen.append], timeout=0.01)
    try:
        with uds_link.open_client(bus, notifier, request_timeout=20, server_timing=False,
                                  params={"rx_flowcontrol_timeout": 20000,
                                          "rx_consecutive_frame_timeout": 20000}) as client:
            client.set_config("p2_timeout", 20)   # a hang guard on this busy machine
            values = client.read_data_by_identifier([dids.SOFTWARE_VERSION, dids.BOOT_STATE]).service_data.values
        assert values[dids.SOFTWARE_VERSION] == OLD
        assert sum(1 for m in seen if m.arbitration_id == 0x7E8) >= 2   # FF + CFs of the answer
        uds_link.send_functional(bus, b"\x3e\x80", notifier)
        pump.wait_until(lambda: any(f.id == 0x7DF and f.data[:3] == b"\x02\x3e\x80" for f in pump.log),
                        "the functional TesterPresent")
        assert [f.data for f in pump.log if f.id == 0x7DF] == [b"\x02\x3e\x80" + b"\xaa" * 5]
        assert not any(f.from_drive for f in pump.log if f.ms == pump.now and f.data[1:2] == b"\x7e")
    finally:
        notifier.stop()
        pump.stop()
        bus.shutdown()
        dbus.shutdown()


def test_the_security_algorithm_says_what_is_wrong() -> None:
    key = Ed25519PrivateKey.generate()
    with pytest.raises(security.SecurityAccessError, match="service private key"):
        security.security_algo(1, bytes(32), None)
    with pytest.raises(security.SecurityAccessError, match="32"):
        security.security_algo(1, bytes(16), key)
    with pytest.raises(security.SecurityAccessError, match="level 0x01"):
        security.unlock_key(key, 3, bytes(32))
    seed = os.urandom(32)
    # udsoncan passes the odd or the even level: the same key
    assert security.security_algo(2, seed, key) == security.security_algo(1, seed, key)
    key.public_key().verify(security.unlock_key(key, 1, seed), b"HDC-UDS-UNLOCK-1\x01" + seed)


def test_the_boot_state_codec_reads_the_c_encoder(boot) -> None:
    ffi, lib = boot.ffi, boot.lib
    rec = ffi.new("hdc_boot_state_record *")
    rec.running_slot, rec.run_state, rec.target_slot, rec.last_refusal = 1, 3, 0, 9
    rec.target_base = SLOT_A
    rec.slot[0].cls, rec.slot[0].reason, rec.slot[0].marks = 3, 0, 7
    rec.slot[0].version_code, rec.slot[0].sequence = 0x01020304, 0x11223344
    rec.slot[1].cls, rec.slot[1].reason, rec.slot[1].marks = 1, 8, 3
    rec.slot[1].version_code, rec.slot[1].sequence = 0xA0B0C0D0, 0xFFFFFFFE
    out = ffi.new("uint8_t[32]")
    lib.hdc_boot_state_encode(rec, out)
    s = dids.BootState.decode(bytes(out))
    assert (s.running, s.state, s.target, s.target_base, s.last_refusal) == \
        ("B", dids.RunState.ROLLED_BACK, "A", SLOT_A, image.Reason.HASH)
    a, b_ = s.slot("A"), s.slot("B")
    assert (a.cls, a.installed, a.tried, a.confirmed, a.version_code, a.sequence) == \
        (dids.SlotClass.VALID, True, True, True, 0x01020304, 0x11223344)
    assert (b_.cls, b_.reason, b_.installed, b_.tried, b_.confirmed, b_.sequence) == \
        (dids.SlotClass.DAMAGED, image.Reason.SIGNATURE, True, True, False, 0xFFFFFFFE)
    with pytest.raises(ValueError, match="32 bytes"):
        dids.BootState.decode(bytes(16))
