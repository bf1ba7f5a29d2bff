"""The application's UDS profile (firmware/boot/app_uds.c) in-process: its DIDs from the running
image's header and the boot state, the refusals that keep an ARMED or RUNNING drive where it
is, "enter the bootloader", and the confirm counter writing the confirmed mark through the
core's mark writer on the RAM flash, once, after HDC_BOOT_CONFIRM_CYCLES taken cycles."""
from __future__ import annotations

import os
import subprocess
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import can
import cffi
import pytest
from udsoncan.client import Client
from udsoncan.connections import PythonIsoTpConnection

from host.flash import dids, image, keys

from . import bootcore
from .uds_pump import (FramePump, Logged, expect_silence, new_channel, raw_request, refusal_code,
                       uds_tester)

OLD, NEW = "1.0.0", "1.1.0"
BOOT_VERSION = b"hdc-boot 1.0.0 test"
SERIAL = bytes(range(0x30, 0x3C))
CONFIRM_OFFSET = 0x1D0


def payload(seed: int, n: int = 6000) -> bytes:
    return bytes((i * 11 + seed * 5 + (i >> 7)) & 0xFF for i in range(n))


@pytest.fixture(scope="module")
def trial_flash(boot: bootcore.BootLib, keyset: bootcore.KeySet) -> tuple[bytes, bytes]:
    """Slot A confirmed (OLD); NEW installed in B and booted once: B is on trial."""
    medium = bootcore.RamArray(boot)
    bootcore.factory(boot, medium, keyset, payload(1), version=OLD)
    assert bootcore.ok(bootcore.Bootloader(boot, medium, keyset).download(
        bootcore.sign(keyset, payload(2), 1, NEW)))
    return medium.snapshot()


@pytest.fixture
def medium(boot: bootcore.BootLib, trial_flash: tuple[bytes, bytes]) -> bootcore.RamArray:
    m = bootcore.RamArray(boot)
    m.restore(trial_flash)
    return m


@dataclass
class App:
    """The application's UDS on the slot its power-on booted."""
    boot: bootcore.BootLib
    medium: bootcore.RamArray
    ks: bootcore.KeySet
    confirm_cycles: int = 1000
    with_flash: bool = True
    active: Callable[[], bool] = lambda: False
    entered: list[int] = field(default_factory=list)
    resets: list[int] = field(default_factory=list)
    log_len: Callable[[], int] = lambda: 0

    def __post_init__(self) -> None:
        ffi, lib = self.boot.ffi, self.boot.lib
        self.core = bootcore.Bootloader(self.boot, self.medium, self.ks)   # the power-on
        self.running = self.core.boot
        self._active = ffi.callback("bool(void *)", lambda _c: bool(self.active()))
        self._enter = ffi.callback("void(void *)", lambda _c: self.entered.append(self.log_len()))
        self._reset = ffi.callback("void(void *)", lambda _c: self.resets.append(self.log_len()))
        cfg = ffi.new("hdc_app_uds_config *")
        cfg.port.drive_active, cfg.port.enter_bootloader, cfg.port.reset = self._active, self._enter, self._reset
        info = cfg.info
        ffi.memmove(info.boot_version, BOOT_VERSION, len(BOOT_VERSION))
        ffi.memmove(info.sw_version, self.core.slots[self.running].header.version, 32)
        info.hardware_id = self.ks.hardware_id
        ffi.memmove(info.serial, SERIAL, len(SERIAL))
        lib.hdc_boot_state_from_decision(self.core.decision, self.core.slots, self.running, False,
                                         ffi.addressof(info, "boot_state"))
        fp = bytes.fromhex(keys.fingerprint(self.ks.image_pubs[0])) + \
            bytes.fromhex(keys.fingerprint(keys.public_raw(self.ks.service_key)))
        ffi.memmove(info.key_fingerprints, fp, 16)
        cfg.flash = self.medium.flash if self.with_flash else ffi.NULL
        cfg.confirm_cycles = self.confirm_cycles
        self.cfg = cfg
        self.app = ffi.new("hdc_app_uds *")
        assert lib.hdc_app_uds_init(self.app, cfg, 0)

    def receive(self, frame: Any, now: int) -> None:
        self.boot.lib.hdc_app_uds_receive(self.app, frame, now)

    def poll(self, now: int) -> None:
        self.boot.lib.hdc_app_uds_poll(self.app, now)

    def pop(self, now: int, out: Any) -> bool:
        return bool(self.boot.lib.hdc_app_uds_pop_frame(self.app, now, out))

    def cycles(self, n: int) -> list[bool]:
        return [bool(self.boot.lib.hdc_app_uds_cycle_taken(self.app)) for _ in range(n)]


@dataclass
class Bench:
    app: App
    pump: FramePump
    client: Client
    conn: PythonIsoTpConnection
    channel: str

    def nrc(self, fn: Callable[[], Any]) -> int:
        return refusal_code(fn)


@contextmanager
def bench(app: App) -> Iterator[Bench]:
    channel = new_channel()
    bus = can.Bus(interface="virtual", channel=channel)
    pump = FramePump(app.boot.ffi, bus, app.receive, app.poll, app.pop)
    app.log_len = lambda: len(pump.log)
    pump.start()
    try:
        with uds_tester(channel) as (client, conn):
            yield Bench(app, pump, client, conn, channel)
    finally:
        pump.stop()
        bus.shutdown()


def test_the_dids_come_from_the_running_image_and_the_boot_state(boot, medium, keyset) -> None:
    app = App(boot, medium, keyset)
    assert app.running == 1 and app.core.decision.rule == boot.lib.HDC_BOOT_RULE_TRIAL
    with bench(app) as b:
        wanted = [dids.BOOT_VERSION, dids.ACTIVE_SESSION, dids.SOFTWARE_VERSION, dids.HARDWARE_ID,
                  dids.SERIAL_NUMBER, dids.BOOT_STATE, dids.KEY_FINGERPRINTS]
        v = b.client.read_data_by_identifier(wanted).service_data.values
    assert v[dids.SOFTWARE_VERSION] == NEW and v[dids.BOOT_VERSION] == BOOT_VERSION.decode()
    assert v[dids.ACTIVE_SESSION] == 1 and v[dids.HARDWARE_ID] == keyset.hardware_id
    assert v[dids.SERIAL_NUMBER] == SERIAL
    state = v[dids.BOOT_STATE]
    assert state.running == "B" and state.state == dids.RunState.TRIAL
    assert state.target == "AB"[app.core.target]
    b_slot, a_slot = state.slot("B"), state.slot("A")
    assert b_slot.installed and b_slot.tried and not b_slot.confirmed
    assert b_slot.version_code == image.version_code(NEW) and a_slot.confirmed
    assert v[dids.KEY_FINGERPRINTS].image == keys.fingerprint(keyset.image_pubs[0])


def test_the_confirm_mark_is_written_once_after_1000_taken_cycles(boot, medium, keyset) -> None:
    app = App(boot, medium, keyset)
    programs = medium.rf.programs
    assert app.cycles(999) == [False] * 999
    assert medium.rf.programs == programs
    assert app.cycles(1) == [True] and app.app.confirm_result == 0
    assert medium.rf.programs == programs + 1
    assert medium.read(bootcore.SLOT_BASE[1] + CONFIRM_OFFSET, 8) == b"CONFIRMD"
    assert app.cycles(5000) == [False] * 5000 and medium.rf.programs == programs + 1
    with bench(app) as b:
        state = b.client.read_data_by_identifier([dids.BOOT_STATE]).service_data.values[dids.BOOT_STATE]
    assert state.state == dids.RunState.CONFIRMED and state.slot("B").confirmed
    nxt = bootcore.Bootloader(boot, medium, keyset)
    assert nxt.boot == 1 and nxt.decision.rule == boot.lib.HDC_BOOT_RULE_CONFIRMED
    # where the next download goes moved with the confirm: B is now the slot to keep, so A,
    # what the bootloader itself decides from the flash (it was B, the slot on trial)
    assert state.target == "AB"[nxt.target] == "A"


def test_an_image_that_never_confirms_is_rolled_back(boot, medium, keyset) -> None:
    app = App(boot, medium, keyset)
    app.cycles(999)                                # killed one cycle short
    nxt = bootcore.Bootloader(boot, medium, keyset)
    assert nxt.boot == 0 and nxt.decision.rule == boot.lib.HDC_BOOT_RULE_ROLLBACK


def test_a_confirmed_image_writes_nothing(boot, keyset) -> None:
    medium = bootcore.RamArray(boot)
    bootcore.factory(boot, medium, keyset, payload(1), version=OLD)
    app = App(boot, medium, keyset)
    assert app.running == 0
    before = medium.snapshot()
    assert not any(app.cycles(3000))
    assert medium.snapshot() == before


@pytest.mark.parametrize("kw", [{"confirm_cycles": 0}, {"with_flash": False}])
def test_no_confirm_without_a_medium_or_a_count(boot, medium, keyset, kw) -> None:
    app = App(boot, medium, keyset, **kw)
    before = medium.snapshot()
    assert not any(app.cycles(3000))
    assert medium.snapshot() == before


def test_a_failed_confirm_write_is_not_retried(boot, medium, keyset) -> None:
    app = App(boot, medium, keyset)
    app.cycles(999)
    medium.cut_after(0)
    assert app.cycles(1) == [True] and app.app.confirm_result != 0
    medium.power_back()
    ops = medium.ops
    assert not any(app.cycles(3000)) and medium.ops == ops
    assert app.cfg.info.boot_state.run_state == boot.lib.HDC_BOOT_RUN_TRIAL
    assert bootcore.Bootloader(boot, medium, keyset).decision.rule == boot.lib.HDC_BOOT_RULE_ROLLBACK


def test_programming_and_reset_are_refused_0x22_while_armed_or_running(boot, medium, keyset) -> None:
    app = App(boot, medium, keyset, active=lambda: True)
    with bench(app) as b:
        assert b.nrc(lambda: b.client.change_session(2)) == 0x22
        assert b.nrc(lambda: b.client.ecu_reset(1)) == 0x22
        assert b.nrc(lambda: b.client.ecu_reset(3)) == 0x22
        b.client.change_session(3)                 # the extended session is harmless
        assert b.nrc(lambda: b.client.change_session(2)) == 0x22
        b.client.change_session(1)
        bus = can.Bus(interface="virtual", channel=b.channel)
        try:                                       # functional: answered too (0x22 is not muted)
            before = len(b.pump.log)
            bus.send(can.Message(arbitration_id=0x7DF, data=b"\x02\x10\x02" + bytes(5), is_extended_id=False))
            b.pump.wait_until(lambda: any(f.from_drive for f in b.pump.log[before:]), "the answer")
            assert [f.data[:4] for f in b.pump.log[before:] if f.from_drive] == [b"\x03\x7f\x10\x22"]
            # the tester's stack hears that answer too: take it, so it cannot pass for the next
            assert b.conn.wait_frame(timeout=20, exception=True) == b"\x7f\x10\x22"
        finally:
            bus.shutdown()
        assert raw_request(b.conn, b"\x11\x81") == b"\x7f\x11\x22"   # a suppress bit mutes no NRC
        b.pump.advance(100)
    assert app.entered == [] and app.resets == []


def test_programming_when_idle_enters_the_bootloader_after_the_answer(boot, medium, keyset) -> None:
    app = App(boot, medium, keyset)
    with bench(app) as b:
        r = b.client.change_session(2)
        assert r.service_data.p2_server_max == pytest.approx(0.05)
        assert r.service_data.p2_star_server_max == pytest.approx(5.0)
        b.pump.wait_until(lambda: len(app.entered) == 1, "enter the bootloader")
        answered = [f for f in b.pump.log[:app.entered[0]] if f.from_drive and f.data[1:3] == b"\x50\x02"]
        assert answered, "the port left before the answer had gone out"
        b.client.ecu_reset(1)
        b.pump.wait_until(lambda: len(app.resets) == 1, "the reset")
        assert [f for f in b.pump.log[:app.resets[0]] if f.from_drive and f.data[1:3] == b"\x51\x01"]
    assert len(app.entered) == 1 and len(app.resets) == 1


def test_a_drive_armed_after_the_answer_still_stays(boot, medium, keyset) -> None:
    """The check passes, the answer goes out, then the drive is armed before the port would
    leave: it stays (and counts the late refusal)."""
    calls = iter([False])
    app = App(boot, medium, keyset, active=lambda: next(calls, True))
    with bench(app) as b:
        b.client.change_session(2)
        b.pump.wait_until(lambda: app.app.late_refusals == 1, "the late refusal")
    assert app.entered == []


@pytest.mark.parametrize("req", [b"\x27\x01", b"\x31\x01\xff\x00\x44" + bytes(8),
                                 b"\x34\x00\x44" + bytes(8), b"\x36\x01\x00", b"\x37", b"\x23\x44"])
def test_the_programming_services_are_not_the_applications(boot, medium, keyset, req) -> None:
    with bench(App(boot, medium, keyset)) as b:
        assert raw_request(b.conn, req) == bytes([0x7F, req[0], 0x11])
        b.client.change_session(3)
        assert raw_request(b.conn, req) == bytes([0x7F, req[0], 0x11])


def test_a_request_longer_than_64_bytes_gets_flow_control_overflow(boot, medium, keyset) -> None:
    with bench(App(boot, medium, keyset)) as b:
        bus = can.Bus(interface="virtual", channel=b.channel)
        try:
            bus.send(can.Message(arbitration_id=0x7E0, data=b"\x10\x41\x22" + bytes(5), is_extended_id=False))
            msg = bus.recv(timeout=20)
            assert msg is not None and bytes(msg.data) == b"\x32\x00\x00" + b"\xaa" * 5
        finally:
            bus.shutdown()


def test_a_request_of_64_bytes_fits(boot, medium, keyset) -> None:
    """(A test of its own: the tester's can-isotp must not see the overflow FC above, which it
    could take for the answer to its own first frame.) 64 bytes arrive; 31 DIDs are more than
    one request may ask for: 0x13."""
    with bench(App(boot, medium, keyset)) as b:
        assert raw_request(b.conn, b"\x22" + b"\xf1\x89" * 31 + b"\xf1") == b"\x7f\x22\x13"


def test_tester_present(boot, medium, keyset) -> None:
    with bench(App(boot, medium, keyset)) as b:
        assert raw_request(b.conn, b"\x3e\x00") == b"\x7e\x00"
        expect_silence(b.conn, b"\x3e\x80", b.pump)


def test_one_request_per_pass(boot, medium, keyset) -> None:
    """Two requests held (physical and functional): each poll answers one of them."""
    ffi, lib = boot.ffi, boot.lib
    app = App(boot, medium, keyset)
    frame = ffi.new("hdc_isotp_frame *")
    out = ffi.new("hdc_isotp_frame *")
    for can_id, data in ((0x7E0, b"\x03\x22\xf1\x86"), (0x7DF, b"\x02\x3e\x00")):
        frame.id, frame.dlc = can_id, 8
        ffi.memmove(frame.data, data.ljust(8, b"\xaa"), 8)
        app.receive(frame, 0)
    answers = []
    for _ in range(2):
        app.poll(0)
        while app.pop(0, out):
            answers.append(bytes(ffi.buffer(out.data, 8)))
        assert len(answers) == len(set(answers)) and len(answers) in (1, 2)
        if len(answers) == 1:
            assert answers[0][:4] == b"\x04\x62\xf1\x86"
    assert [a[:3] for a in answers] == [b"\x04\x62\xf1", b"\x02\x7e\x00"]


# ---- the test-only build switch of the rollback test (-DHDC_BOOT_NEVER_CONFIRM=1) ----

STUB = r"""
#include "boot_slots.h"
static int calls;
int hdc_boot_mark_confirmed(const hdc_flash *flash, hdc_boot_slot slot)
{ (void)flash; (void)slot; calls++; return 0; }
int stub_confirm_calls(void);
int stub_confirm_calls(void) { return calls; }
"""


@pytest.mark.parametrize("never", [0, 1])
def test_the_never_confirm_switch(boot, medium, keyset, tmp_path: Path, never: int) -> None:
    repo = bootcore.REPO
    srcs = [repo / "firmware" / "boot" / f for f in
            ("app_uds.c", "uds_server.c", "isotp.c", "boot_state_did.c", "boot_map.c")]
    (tmp_path / "stub.c").write_text(STUB)
    so = tmp_path / "libapp.so"
    subprocess.run(["gcc", "-std=c99", "-O1", "-fPIC", "-shared", f"-DHDC_BOOT_NEVER_CONFIRM={never}",
                    "-I" + str(repo / "firmware" / "boot"), "-I" + str(repo / "firmware" / "store"),
                    "-I" + str(repo / "third_party" / "libsodium" / "include" / "sodium"),
                    *map(str, srcs), str(tmp_path / "stub.c"), "-o", str(so)], check=True)
    ffi = cffi.FFI()
    ffi.cdef((bootcore.build_dir() / "hdc_boot.cdef").read_text() + "\nint stub_confirm_calls(void);")
    lib = ffi.dlopen(str(so))
    stub = bootcore.BootLib(ffi, lib)
    core = App(boot, medium, keyset)   # the real core's decision and boot state, copied over
    cfg = ffi.new("hdc_app_uds_config *")
    ffi.memmove(cfg, boot.ffi.buffer(core.cfg), ffi.sizeof("hdc_app_uds_config"))
    cfg.port.drive_active = cb_active = ffi.callback("bool(void *)", lambda _c: False)
    cfg.port.enter_bootloader = cb_enter = ffi.callback("void(void *)", lambda _c: None)
    cfg.port.reset = cb_reset = ffi.callback("void(void *)", lambda _c: None)
    cfg.flash = ffi.cast("hdc_flash *", 1)     # never dereferenced by the stub
    app = ffi.new("hdc_app_uds *")
    assert lib.hdc_app_uds_init(app, cfg, 0)
    taken = [bool(lib.hdc_app_uds_cycle_taken(app)) for _ in range(2000)]
    assert lib.stub_confirm_calls() == (0 if never else 1)
    assert taken.count(True) == (0 if never else 1)
    del cb_active, cb_enter, cb_reset, stub
