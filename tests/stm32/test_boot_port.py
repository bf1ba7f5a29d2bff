"""The STM32G474 bootloader's port and the application's UDS on the register-level fakes.

Bootloader (boot_port.c, boot_harness.c): the backup-register mailbox and hand-off, the RNG's
health checks, reset-then-jump (what the reset handler loads into VTOR, MSP and PC, and when
it refuses to), the listen window before a boot, the programming session on request, S3 and
ECUReset. Application (drive_port.c + drive_uds.c, port_harness.c): the confirm mark written
while RUNNING without a WWDG trip, DSC 02 and ECUReset refused while ARMED/RUNNING and
carried out when IDLE, and the TX rule (a UDS frame only into an empty FIFO, after the
cycle's frames, at most one per cycle)."""
from __future__ import annotations

import struct
import zlib
from typing import Any

import can
import pytest

from host.flash import image
from protocol.codec import FrameRejected

from .g4_boot import (CONFIRMED, FLASH_BASE, JUMP, MB_BOOT_A, MB_BOOT_B, MB_NONE,
                      MB_PROGRAMMING, NO_IMAGE, NONE, RESET, SESSION_PROGRAMMING, SLOT_BASE,
                      TRIAL, Boot, signed)
from .g4_fake import G4Fake
from .test_port_wwdg import RUNNING, PortBench

TAG = 0x48444300
APB1ENR1, PWR_CR1 = 0x58, 0x00
REQ, RESP, FUNC = 0x7E0, 0x7E8, 0x7DF


def sf(*payload: int) -> bytes:
    """An ISO-TP single frame, padded as the host pads (0xAA)."""
    return bytes([len(payload), *payload]).ljust(8, b"\xaa")


@pytest.fixture()
def bl(boot: G4Fake) -> Boot:
    b = Boot(boot)
    b.blank()
    b.lib.h_boot_set_cycle_step(17_000)          # 100 us per DWT read
    return b


def uds_out(fake: G4Fake) -> list[bytes]:
    """Frames the bootloader put on the bus (it sends nothing else)."""
    out = []
    while (t := fake.pop_tx()) is not None:
        t0, t1, d0, d1 = t
        assert t0 >> 18 & 0x7FF == RESP and t1 >> 16 & 0xF == 8       # 0x7E8, DLC 8
        out.append(d0.to_bytes(4, "little") + d1.to_bytes(4, "little"))
    return out


def passes_until(b: Boot, limit_ms: int) -> tuple[int, int]:
    """Passes until an action or limit_ms of fake time: (action, ms at it)."""
    start = b.stat("now_ms")
    while b.stat("now_ms") - start < limit_ms:
        action = b.pass_()
        if action != NONE:
            return action, b.stat("now_ms") - start
    return NONE, b.stat("now_ms") - start


# ---- the mailbox and the hand-off -----------------------------------------------------------

def test_the_mailbox_survives_a_reset_and_is_taken_once(bl: Boot) -> None:
    lib = bl.lib
    lib.h_mailbox_put(MB_PROGRAMMING)
    assert lib.fake_backup_register(0) == TAG | 1 and lib.fake_backup_register(1) == ~(TAG | 1) & 0xFFFFFFFF
    assert lib.fake_backup_stat(b"refused_writes") == 0
    assert (lib.fake_rcc_peek(APB1ENR1), lib.fake_pwr_peek(PWR_CR1)) == (0, 0)   # put back
    lib.fake_backup_reset()                                            # a system reset
    assert lib.h_mailbox_take() == MB_PROGRAMMING
    assert lib.h_mailbox_take() == MB_NONE                             # cleared by the take
    lib.fake_backup_set_register(0, TAG | 2)
    lib.fake_backup_set_register(1, 0x12345678)                        # a torn pair
    assert lib.h_mailbox_take() == MB_NONE
    lib.fake_backup_set_register(0, 0x00000002)                        # not our tag
    lib.fake_backup_set_register(1, 0xFFFFFFFD)
    assert lib.h_mailbox_take() == MB_NONE
    lib.h_mailbox_put(MB_BOOT_B)
    lib.fake_backup_power_loss()                                       # VDD and VBAT gone
    assert lib.h_mailbox_take() == MB_NONE


def test_the_hand_off_round_trips_and_refuses_a_damaged_copy(bl: Boot) -> None:
    lib, ffi = bl.lib, bl.ffi
    fields = [1, 1, 0, 9, 0x0800C000, 3, 0, 7, 0x01020300, 4, 3, 0, 1, 0x01000000, 3]
    fp = bytes(range(0xA0, 0xB0))
    lib.h_handoff_put(ffi.new("uint32_t[15]", fields), fp)
    out, fp_out = ffi.new("uint32_t[15]"), ffi.new("uint8_t[16]")
    assert lib.h_handoff_get(out, fp_out) == 1
    assert list(out) == fields and bytes(fp_out) == fp
    lib.fake_backup_set_register(5, lib.fake_backup_register(5) ^ 0x100)   # one bit
    assert lib.h_handoff_get(out, fp_out) == 0
    lib.fake_backup_power_loss()
    assert lib.h_handoff_get(out, fp_out) == 0


# ---- the RNG -------------------------------------------------------------------------------

def rng_fill(b: Boot, n: int = 16) -> bytes | None:
    buf = b.ffi.new("uint8_t[]", n)
    return bytes(buf) if b.lib.h_rng_fill(buf, n) else None


def test_the_rng_gives_fresh_words(bl: Boot) -> None:
    assert bl.lib.h_rng_init() == 1
    seeds = {rng_fill(bl) for _ in range(50)}
    assert None not in seeds and len(seeds) == 50


@pytest.mark.parametrize("fault, recovers", [(1, True), (2, False), (3, False), (4, False)])
def test_the_rng_refuses_on_a_failed_health_check(bl: Boot, fault: int, recovers: bool) -> None:
    """1 seed error (the RNG restarts: the next request works), 2 clock error, 3 a stuck
    output (two equal words), 4 no DRDY (a bounded wait)."""
    assert bl.lib.h_rng_init() == 1 and rng_fill(bl) is not None
    bl.lib.fake_rng_set_fault(fault)
    assert rng_fill(bl) is None
    assert bl.lib.h_rng_stat(b"failures") == 1
    assert (rng_fill(bl) is not None) == recovers
    if fault == 1:
        assert bl.lib.h_rng_stat(b"restarts") == 1


# ---- reset-then-jump -------------------------------------------------------------------------

def at_reset(b: Boot) -> tuple[int, bool, tuple[int, int, int]]:
    cmd, vtor, msp, pc = (b.ffi.new("uint32_t *") for _ in range(4))
    ok = bool(b.lib.h_boot_at_reset(cmd, vtor, msp, pc))
    return int(cmd[0]), ok, (int(vtor[0]), int(msp[0]), int(pc[0]))


@pytest.mark.parametrize("slot, command", [(0, MB_BOOT_A), (1, MB_BOOT_B)])
def test_reset_then_jump_loads_the_slots_table(bl: Boot, slot: int, command: int) -> None:
    img = signed(slot)
    bl.install(slot, img)
    bl.lib.h_mailbox_put(command)
    bl.lib.fake_backup_reset()                                       # SYSRESETREQ
    cmd, ok, (vtor, msp, pc) = at_reset(bl)
    msp_img, pc_img = struct.unpack_from("<II", img, 0x200)
    assert (cmd, ok) == (command, True)
    assert vtor == SLOT_BASE[slot] + 0x200 and vtor % 512 == 0
    assert (msp, pc) == (msp_img, pc_img) == (0x10008000, pc_img) and pc & 1
    assert bl.lib.fake_backup_register(0) == bl.lib.fake_backup_register(1) == 0  # taken
    assert (bl.lib.fake_rcc_peek(APB1ENR1), bl.lib.fake_pwr_peek(PWR_CR1)) == (0, 0)
    assert bl.fake.flash_stat("fatal_nmis") == 0


def test_reset_then_jump_refuses_what_is_not_an_application(bl: Boot) -> None:
    lib = bl.lib
    lib.h_mailbox_put(MB_BOOT_A)                                     # slot A erased
    assert at_reset(bl)[:2] == (MB_BOOT_A, False)
    img = bytearray(signed(0))
    struct.pack_into("<I", img, 0x200, 0x08001000)                   # a stack in flash
    bl.install(0, bytes(img))
    lib.h_mailbox_put(MB_BOOT_A)
    assert at_reset(bl)[1] is False
    bl.install(0, signed(0))
    lib.fake_flash_set_torn(SLOT_BASE[0] - FLASH_BASE + 0x200, 1)      # a torn vector
    lib.h_mailbox_put(MB_BOOT_A)
    assert at_reset(bl)[1] is False and bl.fake.flash_stat("fatal_nmis") == 0
    lib.h_mailbox_put(MB_PROGRAMMING)
    assert at_reset(bl)[:2] == (MB_PROGRAMMING, False)
    assert at_reset(bl)[:2] == (MB_NONE, False)


@pytest.mark.parametrize("msp, pc, ok", [
    (0x10008000, 0x0800C200 + 472 + 1, True),
    (0x20018000, 0x08037FFF, True),
    (0x10008000, 0x0800C200 + 472, False),       # no Thumb bit
    (0x10008000, 0x0800C201, False),             # inside the table
    (0x10008000, 0x08040001, False),             # slot B's code from slot A's table
    (0x10008004, 0x0800D001, False),             # stack not 8-aligned
    (0x10000000, 0x0800D001, False),             # an empty stack below CCM SRAM
    (0x20018008, 0x0800D001, False),             # past SRAM2
    (0xFFFFFFFF, 0xFFFFFFFF, False),             # erased flash
])
def test_the_vector_checks(bl: Boot, msp: int, pc: int, ok: bool) -> None:
    bl.fake.array_write(SLOT_BASE[0] - FLASH_BASE + 0x200, struct.pack("<II", msp, pc))
    bl.lib.h_mailbox_put(MB_BOOT_A)
    assert at_reset(bl)[1] == ok


# ---- the bootloader's start and its passes ---------------------------------------------------

def handoff(b: Boot) -> list[int] | None:
    out, fp = b.ffi.new("uint32_t[15]"), b.ffi.new("uint8_t[16]")
    return list(out) if b.lib.h_handoff_get(out, fp) else None


def test_a_confirmed_image_boots_after_the_listen_window(bl: Boot) -> None:
    bl.install(0, signed(0, size=40_000))
    bl.start()
    assert (bl.stat("rule"), bl.stat("boot"), bl.stat("listening")) == (CONFIRMED, 0, 1)
    assert bl.lib.h_boot_watchdog_feeds() >= 4                        # fed while it hashed
    action, at_ms = passes_until(bl, 1000)
    assert action == JUMP and 100 <= at_ms < 110
    assert bl.lib.h_boot_leave() == 1
    assert bl.lib.fake_backup_register(0) == TAG | MB_BOOT_A
    state = handoff(bl)
    assert state is not None and state[:3] == [0, 0, 1]                # runs A, confirmed, target B
    bl.lib.fake_backup_reset()
    cmd, ok, (vtor, _, _) = at_reset(bl)
    assert (cmd, ok, vtor) == (MB_BOOT_A, True, 0x0800C200)


def test_a_new_image_is_marked_tried_before_its_first_boot(bl: Boot) -> None:
    bl.install(0, signed(0), sequence=1)
    bl.install(1, signed(1, "1.1.0"), sequence=2, confirmed=False)
    bl.start()
    assert (bl.stat("rule"), bl.stat("boot")) == (TRIAL, 1)
    assert bl.fake.array_read(SLOT_BASE[1] - FLASH_BASE + image.MARK_TRIED, 8) == image.TRIED_VALUE
    assert passes_until(bl, 1000)[0] == JUMP
    bl.lib.h_boot_leave()
    assert bl.lib.fake_backup_register(0) == TAG | MB_BOOT_B
    # a download during the trial goes to B itself: A, the confirmed one, is protected
    assert handoff(bl)[:3] == [1, TRIAL, 1]                           # type: ignore[index]


def test_a_programming_session_in_the_window_keeps_the_bootloader(bl: Boot) -> None:
    bl.install(0, signed(0))
    bl.start()
    assert bl.fake.push(REQ, sf(0x10, 0x02)) == 0
    bl.lib.h_can_isr()
    assert passes_until(bl, 300)[0] == NONE
    assert bl.lib.h_boot_uds_session() == SESSION_PROGRAMMING and bl.stat("listening") == 0
    assert uds_out(bl.fake) == [sf(0x50, 0x02, 0x00, 0x32, 0x01, 0xF4)]  # P2 50 ms, P2* 5 s


def test_the_application_s_request_starts_the_programming_session(bl: Boot) -> None:
    bl.install(0, signed(0))
    bl.lib.h_mailbox_put(MB_PROGRAMMING)
    bl.lib.fake_backup_reset()
    cmd, ok, _ = at_reset(bl)
    assert (cmd, ok) == (MB_PROGRAMMING, False)
    bl.start(programming=True)
    assert bl.lib.h_boot_uds_session() == SESSION_PROGRAMMING and bl.stat("listening") == 0
    assert passes_until(bl, 500)[0] == NONE


def test_s3_in_the_programming_session_resets_into_the_image(bl: Boot) -> None:
    bl.install(0, signed(0))
    bl.start(programming=True)
    bl.lib.h_boot_set_cycle_step(170_000)                              # 1 ms per read
    action, at_ms = passes_until(bl, 8000)
    assert action == RESET and 5000 <= at_ms < 5100
    assert bl.lib.fake_backup_register(0) == 0                        # nothing left for the reset


def test_without_an_image_the_bootloader_waits_for_a_tester(bl: Boot) -> None:
    bl.start()
    assert (bl.stat("rule"), bl.stat("boot"), bl.stat("listening")) == (NO_IMAGE, -1, 0)
    bl.lib.h_boot_set_cycle_step(170_000)
    assert passes_until(bl, 8000)[0] == NONE


def test_ecu_reset_is_answered_then_carried_out(bl: Boot) -> None:
    bl.start()
    bl.fake.push(REQ, sf(0x11, 0x01))
    bl.lib.h_can_isr()
    action, _ = passes_until(bl, 200)
    assert action == RESET and uds_out(bl.fake) == [sf(0x51, 0x01)]


def test_the_bootloader_hears_only_the_uds_ids(bl: Boot) -> None:
    bl.start()
    for can_id in (0x080, 0x101, 0x7E8, 0x7E1):
        assert bl.fake.push(can_id, b"\x02\x10\x02") == 2               # rejected by the filters
    assert bl.fake.push(FUNC, sf(0x3E, 0x00)) == 0
    bl.lib.h_can_isr()
    passes_until(bl, 50)
    assert uds_out(bl.fake) == [sf(0x7E, 0x00)]                       # TesterPresent, functional


# ---- the application's UDS on the drive port ----------------------------------------------

class UdsBench(PortBench):
    """PortBench on a flash that holds this image in slot A (a trial: installed and tried,
    not confirmed), with the tester's frames on 0x7E0 and its answers on 0x7E8 apart."""

    def __init__(self, port: G4Fake) -> None:
        super().__init__(port)
        lib = port.lib
        lib.fake_flash_reset(1)
        port.array_write(0, b"\xff" * 0x80000)
        info = struct.pack("<IIII", 0x49424448, 1, image.HW_STM32G474_REV1, 0) + b"boot-9.9.9".ljust(32, b"\0")
        port.array_write(0xBF00, info)                                # the bootloader's block
        self.img = signed(0, "1.4.2")
        base = SLOT_BASE[0] - FLASH_BASE
        port.array_write(base, self.img)
        port.array_write(base + image.MARK_INSTALLED, image.installed_mark(1))
        port.array_write(base + image.MARK_TRIED, image.TRIED_VALUE)
        lib.fake_backup_power_loss()
        lib.fake_flash_set_guard(base, base + 2048)                  # the header page only
        assert lib.h_port_start(0, 0) == 0
        lib.h_port_set_cycle_step(170)
        self.uds: list[bytes] = []

    def drain(self) -> list[Any]:
        """The drive's frames decoded; UDS answers kept in self.uds (and a marker kept in the
        returned order, so tests can see where they went)."""
        out: list[Any] = []
        while (t := self.port.pop_tx()) is not None:
            t0, t1, d0, d1 = t
            can_id = t0 >> 18 & 0x7FF
            data = (d0.to_bytes(4, "little") + d1.to_bytes(4, "little"))[:t1 >> 16 & 0xF]
            if can_id == RESP:
                self.uds.append(data)
                out.append("UDS")
                continue
            try:
                out.append(self.rx.decode(can.Message(arbitration_id=can_id, data=data,
                                                      is_extended_id=False)))
            except FrameRejected:
                pass
        self.sent.extend(f for f in out if f != "UDS")
        return out

    def fake_log(self) -> list[tuple[int, int, int]]:
        return self.port.flash_log()

    def request(self, *payload: int) -> None:
        self.push_raw(REQ, sf(*payload))

    def push_raw(self, can_id: int, data: bytes) -> None:
        assert self.port.push(can_id, data) == 0
        self.lib.h_can_isr()

    def cycle_then_idle_pass(self) -> tuple[list[Any], list[Any]]:
        """One follower cycle, its frames taken off the bus, then one more loop pass."""
        first = self.follower_cycle()
        self.wd.advance_us(50)
        self.lib.h_port_poll()
        return first, self.drain()


@pytest.fixture()
def app(port: G4Fake) -> UdsBench:
    return UdsBench(port)


def test_the_application_reads_its_own_header_and_the_boot_info(app: UdsBench) -> None:
    assert app.stat("uds_ready") == 1 and app.stat("handoff_found") == 0
    assert app.stat("run_state") == TRIAL and app.stat("own_marks") == 1 | 2
    app.request(0x22, 0xF1, 0x89)
    _, after = app.cycle_then_idle_pass()
    assert after == ["UDS"] and app.uds[0][:5] == bytes([0x10, 35, 0x62, 0xF1, 0x89])
    app.push_raw(REQ, bytes([0x30, 0, 0]).ljust(8, b"\xaa"))        # flow control: all at once
    for _ in range(6):
        app.cycle_then_idle_pass()
    payload = app.uds[0][5:8] + b"".join(f[1:8] for f in app.uds[1:])
    assert payload[:32].rstrip(b"\0") == b"1.4.2+test"
    assert [f[0] for f in app.uds[1:]] == [0x21, 0x22, 0x23, 0x24, 0x25]


def test_one_uds_frame_per_cycle_into_an_empty_fifo_after_the_cycle(app: UdsBench) -> None:
    app.run_until_running()
    app.uds.clear()
    app.request(0x22, 0xF1, 0x89, 0xF1, 0x80)                       # 67 B: FF + 9 CFs
    app.cycle_then_idle_pass()
    app.push_raw(REQ, bytes([0x30, 0, 0]).ljust(8, b"\xaa"))
    for _ in range(12):
        first, after = app.cycle_then_idle_pass()
        assert "UDS" not in first                                   # never with the cycle's frames
        assert after in ([], ["UDS"])                               # one, alone, once the FIFO emptied
        assert any(getattr(f, "name", "") == "TORQUE_CMD" for f in first)
    assert len(app.uds) == 10 and app.state == RUNNING
    assert app.wd.resets == 0 and app.stat("failed") == 0


@pytest.mark.parametrize("request_", [(0x10, 0x02), (0x11, 0x01), (0x11, 0x03)])
def test_dsc_programming_and_ecu_reset_are_refused_while_running(app: UdsBench,
                                                                 request_: tuple[int, int]) -> None:
    app.run_until_running()
    app.uds.clear()
    app.request(*request_)
    for _ in range(3):
        app.cycle_then_idle_pass()
    assert app.uds == [sf(0x7F, request_[0], 0x22)]
    assert app.stat("system_resets") == 0 and app.lib.fake_backup_register(0) == 0
    assert app.state == RUNNING and app.wd.resets == 0


def test_dsc_programming_when_idle_resets_into_the_bootloader(app: UdsBench) -> None:
    app.request(0x10, 0x02)
    for _ in range(3):
        app.cycle_then_idle_pass()
    assert app.uds == [sf(0x50, 0x02, 0x00, 0x32, 0x01, 0xF4)]
    assert app.stat("system_resets") == 1
    assert app.lib.fake_backup_register(0) == TAG | MB_PROGRAMMING


def test_ecu_reset_when_idle_resets_without_a_mailbox(app: UdsBench) -> None:
    app.request(0x11, 0x01)
    for _ in range(3):
        app.cycle_then_idle_pass()
    assert app.uds == [sf(0x51, 0x01)] and app.stat("system_resets") == 1
    assert app.lib.fake_backup_register(0) == 0


def test_the_confirm_mark_is_written_while_running_without_a_wwdg_trip(app: UdsBench) -> None:
    """Q5: after 1000 taken SYNCs (any state) one double word at slot A + 0x1D0, programmed
    right after a cycle's frames; 90 us of programming (DS12288-like) inside a RUNNING cycle
    never trips the WWDG, and nothing else of the flash is written."""
    lib = app.lib
    lib.fake_flash_set_op_time_us(22_000, 90)
    lib.fake_flash_clear_log()
    app.run_until_running()
    mark = SLOT_BASE[0] - FLASH_BASE + image.MARK_CONFIRMED
    while app.stat("cycles_taken") < 999:
        (t,) = [f for f in app.follower_cycle() if getattr(f, "name", "") == "TORQUE_CMD"]
        assert t.signals["drive_state"] == RUNNING
    assert app.port.array_read(mark, 8) == b"\xff" * 8 and app.stat("confirm_done") == 0
    app.follower_cycle()
    assert app.port.array_read(mark, 8) == image.CONFIRMED_VALUE
    assert app.stat("confirm_done") == 1 and app.stat("confirm_result") == 0
    assert app.stat("run_state") == CONFIRMED and app.stat("own_marks") & 4
    assert app.fake_log() == [(2, mark, 0)]
    assert lib.fake_flash_stat(b"program_outside") == lib.fake_flash_stat(b"erase_outside") == 0
    for _ in range(50):
        app.follower_cycle()
    assert app.wd.resets == 0 and app.stat("failed") == 0 and app.stat("holds") == 0
    assert app.state == RUNNING and lib.fake_flash_stat(b"programs") == 1


def test_a_confirmed_image_writes_no_mark(port: G4Fake) -> None:
    bench = UdsBench(port)
    port.array_write(SLOT_BASE[0] - FLASH_BASE + image.MARK_CONFIRMED, image.CONFIRMED_VALUE)
    assert port.lib.h_port_start(0, 0) == 0
    port.lib.h_port_set_cycle_step(170)
    assert bench.stat("run_state") == CONFIRMED
    port.lib.fake_flash_clear_log()
    for _ in range(1005):
        bench.follower_cycle()
    assert port.flash_log() == [] and bench.stat("confirm_done") == 1


def _handoff_words(state: list[int], fp: bytes) -> list[int]:
    w = [state[0] | state[1] << 8 | state[2] << 16 | state[3] << 24, state[4]]
    for i in range(2):
        s = state[5 + 5 * i:10 + 5 * i]
        w += [s[0] | s[1] << 8 | s[2] << 16, s[3], s[4]]
    w += list(struct.unpack("<4I", fp))
    return w + [zlib.crc32(struct.pack("<12I", *w))]


def test_the_application_takes_the_bootloader_s_hand_off(port: G4Fake) -> None:
    bench = UdsBench(port)
    words = _handoff_words([0, 3, 1, 0, 0x08040000, 3, 0, 7, 0x01040200, 1, 1, 9, 1, 0x01050000, 2],
                           bytes(16))
    for i, w in enumerate(words):
        port.lib.fake_backup_set_register(2 + i, w)
    assert port.lib.h_port_start(0, 0) == 0
    assert bench.stat("handoff_found") == 1
    assert bench.stat("run_state") == 3                             # ROLLED_BACK, as it said
    assert bench.stat("own_marks") == 1 | 2                         # but its marks from flash
