"""The drive's ISO-TP (firmware/boot/isotp.c) against python can-isotp on a python-can virtual
bus, and against hand-made frames where a test needs one exact frame (timeouts, wrong SN).

The C side is an echo: every message it receives it sends back. Its clock is the pump's
simulated one (uds_pump.py): N_Cr and N_Bs expire only when a test advances it."""
from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import can
import isotp
import pytest

from host.flash import uds_link

from . import bootcore
from .uds_pump import HANG_GUARD_S, TESTER_PARAMS, FramePump, Logged, new_channel

REQ, RESP, FUNC = 0x7E0, 0x7E8, 0x7DF
TX_CF = 3


class Echo:
    """The C ISO-TP with the drive's ids; what it receives it answers with the same bytes."""

    def __init__(self, boot: bootcore.BootLib, rx_cap: int = 4095, block_size: int = 0,
                 st_min: int = 0, echo: bool = True) -> None:
        self.ffi, self.lib = boot.ffi, boot.lib
        self.rx = self.ffi.new("uint8_t[]", rx_cap)
        self.tx = self.ffi.new("uint8_t[4095]")
        cfg = self.ffi.new("hdc_isotp_config *")
        cfg.rx_id, cfg.tx_id, cfg.func_id = REQ, RESP, FUNC
        cfg.rx_buf, cfg.rx_cap = self.rx, rx_cap
        cfg.block_size, cfg.st_min, cfg.padding = block_size, st_min, 0xAA
        cfg.n_bs_ms = cfg.n_cr_ms = 1000
        self.tp = self.ffi.new("hdc_isotp *")
        assert self.lib.hdc_isotp_init(self.tp, cfg)
        self.echo = echo
        self.messages: list[tuple[bytes, bool]] = []
        self._data = self.ffi.new("uint8_t **")
        self._len = self.ffi.new("uint16_t *")
        self._func = self.ffi.new("bool *")

    def receive(self, frame: Any, now: int) -> None:
        self.lib.hdc_isotp_receive(self.tp, frame, now)

    def take(self) -> tuple[bytes, bool] | None:
        if not self.lib.hdc_isotp_message(self.tp, self._data, self._len, self._func):
            return None
        msg = (bytes(self.ffi.buffer(self._data[0], self._len[0])), bool(self._func[0]))
        self.lib.hdc_isotp_release(self.tp, msg[1])
        return msg

    def poll(self, now: int) -> None:
        self.lib.hdc_isotp_tick(self.tp, now)
        if not self.echo or self.lib.hdc_isotp_tx_busy(self.tp):
            return
        msg = self.take()
        if msg is not None:
            self.messages.append(msg)
            self.send(msg[0], now)

    def send(self, data: bytes, now: int) -> None:
        self.ffi.memmove(self.tx, data, len(data))
        assert self.lib.hdc_isotp_send(self.tp, self.tx, len(data), now)

    def pop(self, now: int, out: Any) -> bool:
        return bool(self.lib.hdc_isotp_pop_frame(self.tp, now, out))

    def waiting(self) -> bool:
        return self.tp.tx_state == TX_CF

    @property
    def counters(self) -> Any:
        return self.tp.counters


@contextmanager
def running(echo: Echo, auto_advance: bool = False) -> Iterator[tuple[FramePump, str]]:
    channel = new_channel()
    bus = can.Bus(interface="virtual", channel=channel)
    pump = FramePump(echo.ffi, bus, echo.receive, echo.poll, echo.pop, echo.waiting,
                     auto_advance=auto_advance).start()
    try:
        yield pump, channel
    finally:
        pump.stop()
        bus.shutdown()


@contextmanager
def python_isotp(channel: str, **params: Any) -> Iterator[isotp.CanStack]:
    bus = can.Bus(interface="virtual", channel=channel)
    p = dict(TESTER_PARAMS)
    p.update(params)
    stack = uds_link.can_stack(bus, params=p)
    stack.start()
    try:
        yield stack
    finally:
        stack.stop()
        bus.shutdown()


@contextmanager
def raw_bus(channel: str) -> Iterator[can.BusABC]:
    bus = can.Bus(interface="virtual", channel=channel)
    try:
        yield bus
    finally:
        bus.shutdown()


def exchange(stack: isotp.CanStack, data: bytes) -> bytes:
    stack.send(data)
    got = stack.recv(block=True, timeout=HANG_GUARD_S)
    assert got is not None, "hang guard: no echo"
    return bytes(got)


def send_raw(bus: can.BusABC, data: bytes, can_id: int = REQ) -> None:
    bus.send(can.Message(arbitration_id=can_id, data=data, is_extended_id=False))


def recv_drive(bus: can.BusABC) -> bytes:
    msg = bus.recv(timeout=HANG_GUARD_S)
    assert msg is not None and msg.arbitration_id == RESP, "hang guard: no frame from the drive"
    return bytes(msg.data)


def split_drive_frames(frames: list[Logged]) -> list[tuple[str, Logged]]:
    kinds = {0: "SF", 1: "FF", 2: "CF", 3: "FC"}
    return [(kinds.get(f.data[0] >> 4, "?"), f) for f in frames]


def padding_of_drive_frames(frames: list[Logged]) -> list[bytes]:
    """The bytes after each drive frame's payload, message by message (SF, FF+CFs, FC)."""
    pads = []
    remaining = 0
    for kind, f in split_drive_frames(frames):
        if kind == "SF":
            n = f.data[0] & 0x0F
            pads.append(f.data[1 + n:])
        elif kind == "FF":
            remaining = ((f.data[0] & 0x0F) << 8 | f.data[1]) - 6
        elif kind == "CF":
            take = min(7, remaining)
            remaining -= take
            pads.append(f.data[1 + take:])
        elif kind == "FC":
            pads.append(f.data[3:])
    return pads


LENGTHS = [1, 6, 7, 8, 13, 62, 111, 112, 500, 4095]


def test_messages_of_every_length_class_go_both_ways(boot: bootcore.BootLib) -> None:
    """SF, FF + a few CFs, exactly one SN cycle (6 + 15 x 7 = 111), one past it, the maximum."""
    echo = Echo(boot)
    with running(echo) as (pump, channel), python_isotp(channel) as stack:
        for n in LENGTHS:
            data = os.urandom(n)
            assert exchange(stack, data) == data
    assert [m for m, _ in echo.messages] != [] and [len(m) for m, _ in echo.messages] == LENGTHS
    assert echo.counters.rx_ignored == 0 and echo.counters.tx_aborted == 0


def test_sequence_numbers_wrap_from_15_to_0(boot: bootcore.BootLib) -> None:
    echo = Echo(boot)
    with running(echo) as (pump, channel), python_isotp(channel) as stack:
        data = os.urandom(4095)
        assert exchange(stack, data) == data
        sns = [f.data[0] & 0x0F for kind, f in split_drive_frames(pump.drive_frames()) if kind == "CF"]
    assert len(sns) == (4095 - 6 + 6) // 7 == 585
    assert sns == [(i + 1) % 16 for i in range(585)]


def test_every_frame_the_drive_sends_is_8_bytes_padded_with_0xAA(boot: bootcore.BootLib) -> None:
    echo = Echo(boot)
    with running(echo) as (pump, channel), python_isotp(channel) as stack:
        for n in list(range(1, 21)) + [100, 4095]:
            data = bytes([0x55]) * n   # never 0xAA, so a padding byte cannot hide in the data
            assert exchange(stack, data) == data
        frames = pump.drive_frames()
    assert frames and all(len(f.data) == 8 for f in frames)
    pads = padding_of_drive_frames(frames)
    assert any(pads) and all(set(p) <= {0xAA} for p in pads)
    # flow control frames too: the 22 requests longer than 7 bytes were each answered by one FC
    assert sum(1 for k, _ in split_drive_frames(frames) if k == "FC") == 15


def test_frames_shorter_than_8_bytes_that_hold_their_bytes_are_accepted(boot: bootcore.BootLib) -> None:
    """can-isotp without padding sends SFs and the last CF with only the bytes they carry."""
    echo = Echo(boot)
    with running(echo) as (pump, channel), python_isotp(channel, tx_padding=None) as stack:
        for n in (1, 5, 7, 8, 20, 300):
            data = os.urandom(n)
            assert exchange(stack, data) == data
        short = [f for f in pump.log if not f.from_drive and len(f.data) < 8]
    assert len(short) >= 5
    assert echo.counters.rx_ignored == 0


def test_a_frame_shorter_than_its_pci_says_is_ignored(boot: bootcore.BootLib) -> None:
    echo = Echo(boot, echo=False)
    with running(echo) as (pump, channel), raw_bus(channel) as bus:
        send_raw(bus, bytes([0x05, 1, 2, 3]))          # SF of 5 bytes in a 4-byte frame
        send_raw(bus, bytes([0x10, 0x14, 1, 2, 3, 4]))  # FF in a 6-byte frame
        pump.wait_until(lambda: echo.counters.rx_ignored == 2, "both frames ignored")
        assert pump.call(echo.take) is None
        send_raw(bus, bytes([0x10, 10, 1, 2, 3, 4, 5, 6]))
        recv_drive(bus)
        send_raw(bus, bytes([0x21, 7, 8, 9]))                      # 4 bytes are due, 3 came
        pump.wait_until(lambda: echo.counters.rx_ignored == 3, "the short CF ignored")
        send_raw(bus, bytes([0x21, 7, 8, 9, 10]))                  # exactly what is due: taken
        pump.wait_until(lambda: echo.tp.rx_state == 2, "the message")
        assert pump.call(echo.take) == (bytes(range(1, 11)), False)


def test_block_size_and_stmin_of_the_testers_flow_control_are_kept(boot: bootcore.BootLib) -> None:
    """The tester asks for blocks of 3 CFs at least 5 ms apart: the drive waits for a new FC
    after every third CF, and spaces its CFs by more than 5 ms of its clock."""
    echo = Echo(boot)
    with running(echo, auto_advance=True) as (pump, channel), \
            python_isotp(channel, blocksize=3, stmin=5) as stack:
        data = os.urandom(100)   # FF + 14 CFs
        assert exchange(stack, data) == data
        log = list(pump.log)
    first_ff = next(i for i, f in enumerate(log) if f.from_drive and f.data[0] >> 4 == 1)
    after = log[first_ff:]
    cfs_since_fc = 0
    last_cf_ms = None
    cf_count = 0
    for f in after:
        if not f.from_drive and f.data[0] >> 4 == 3:
            assert f.data[1] == 3 and f.data[2] == 5
            cfs_since_fc = 0
            last_cf_ms = None   # the first CF after a FC may follow it at once
        elif f.from_drive and f.data[0] >> 4 == 2:
            cf_count += 1
            cfs_since_fc += 1
            assert cfs_since_fc <= 3, "more CFs than the block size before a new FC"
            if last_cf_ms is not None:
                assert f.ms - last_cf_ms > 5
            last_cf_ms = f.ms
    assert cf_count == 14


def test_the_drives_flow_control_announces_its_block_size_and_stmin(boot: bootcore.BootLib) -> None:
    """The C receiver with BS 4 / STmin 2: a new FC after every 4th CF of the tester."""
    echo = Echo(boot, block_size=4, st_min=2)
    with running(echo) as (pump, channel), python_isotp(channel) as stack:
        data = os.urandom(100)   # FF + 14 CFs: FCs after the FF and after CFs 4, 8, 12
        assert exchange(stack, data) == data
        log = list(pump.log)
    fcs = [f for f in log if f.from_drive and f.data[0] >> 4 == 3]
    assert [f.data[:3] for f in fcs] == [bytes([0x30, 4, 2])] * 4
    run = 0
    for f in log:
        if f.from_drive and f.data[0] >> 4 == 3:
            run = 0
        elif not f.from_drive and f.data[0] >> 4 == 2:
            run += 1
            assert run <= 4


def test_a_first_frame_longer_than_the_buffer_gets_flow_control_overflow(boot: bootcore.BootLib) -> None:
    errors: list[Exception] = []
    echo = Echo(boot, rx_cap=64)
    with running(echo) as (pump, channel):
        bus = can.Bus(interface="virtual", channel=channel)
        stack = uds_link.can_stack(bus, params=dict(TESTER_PARAMS))
        stack.error_handler = errors.append
        stack.start()
        try:
            stack.send(os.urandom(65))
            pump.wait_until(lambda: echo.counters.rx_overflows == 1, "the overflow")
            pump.wait_until(lambda: bool(errors), "can-isotp's overflow error")
            assert exchange(stack, bytes(64)) == bytes(64)   # the largest that fits still does
        finally:
            stack.stop()
            bus.shutdown()
        fcs = [f for f in pump.drive_frames() if f.data[0] >> 4 == 3]
    assert fcs[0].data == bytes([0x32, 0, 0]) + bytes([0xAA] * 5)
    assert any(isinstance(e, isotp.errors.OverflowError) for e in errors)
    assert [len(m) for m, _ in echo.messages] == [64]


def test_a_reception_that_goes_silent_is_dropped_after_n_cr(boot: bootcore.BootLib) -> None:
    echo = Echo(boot, echo=False)
    with running(echo) as (pump, channel), raw_bus(channel) as bus:
        send_raw(bus, bytes([0x10, 20, 1, 2, 3, 4, 5, 6]))
        assert recv_drive(bus)[:3] == bytes([0x30, 0, 0])
        send_raw(bus, bytes([0x21, 7, 8, 9, 10, 11, 12, 13]))
        pump.wait_until(lambda: echo.tp.rx_got == 13, "the first CF")
        pump.advance(999)
        assert echo.counters.rx_timeouts == 0
        pump.advance(1)
        assert echo.counters.rx_timeouts == 1
        send_raw(bus, bytes([0x22, 14, 15, 16, 17, 18, 19, 20]))   # too late: not a CF of anything
        pump.wait_until(lambda: echo.counters.rx_ignored == 1, "the late CF ignored")
        assert pump.call(echo.take) is None
        send_raw(bus, bytes([0x02, 0x3E, 0x00]))
        pump.wait_until(lambda: echo.tp.rx_state == 2, "a fresh single frame")
        assert pump.call(echo.take) == (bytes([0x3E, 0x00]), False)


def test_a_wrong_sequence_number_aborts_the_reception(boot: bootcore.BootLib) -> None:
    echo = Echo(boot, echo=False)
    with running(echo) as (pump, channel), raw_bus(channel) as bus:
        send_raw(bus, bytes([0x10, 20, 1, 2, 3, 4, 5, 6]))
        recv_drive(bus)
        send_raw(bus, bytes([0x22, 7, 8, 9, 10, 11, 12, 13]))      # SN 2 where 1 is due
        pump.wait_until(lambda: echo.counters.rx_wrong_sn == 1, "the wrong SN")
        send_raw(bus, bytes([0x21, 7, 8, 9, 10, 11, 12, 13]))
        pump.wait_until(lambda: echo.counters.rx_ignored == 1, "the CF after the abort ignored")
        assert pump.call(echo.take) is None


def test_our_sender_gives_up_after_n_bs_without_flow_control(boot: bootcore.BootLib) -> None:
    echo = Echo(boot, echo=False)
    with running(echo) as (pump, channel), raw_bus(channel) as bus:
        pump.call(lambda: echo.send(bytes(range(20)), pump.now))
        assert recv_drive(bus)[:2] == bytes([0x10, 20])
        pump.advance(999)
        assert echo.lib.hdc_isotp_tx_busy(echo.tp)
        pump.advance(1)
        assert not echo.lib.hdc_isotp_tx_busy(echo.tp) and echo.counters.tx_aborted == 1


def test_flow_control_wait_restarts_n_bs_and_too_many_waits_abandon(boot: bootcore.BootLib) -> None:
    echo = Echo(boot, echo=False)
    with running(echo) as (pump, channel), raw_bus(channel) as bus:
        pump.call(lambda: echo.send(bytes(range(19)), pump.now))
        recv_drive(bus)
        pump.advance(900)
        send_raw(bus, bytes([0x31, 0, 0]))                         # WAIT
        pump.wait_until(lambda: echo.tp.tx_waits == 1, "the WAIT")
        pump.advance(900)                                          # 1800 ms after the FF
        assert echo.lib.hdc_isotp_tx_busy(echo.tp)
        send_raw(bus, bytes([0x30, 0, 0]))                         # CTS
        cfs = [recv_drive(bus), recv_drive(bus)]
        assert [c[0] for c in cfs] == [0x21, 0x22]
        assert bytes(cfs[0][1:]) + bytes(cfs[1][1:7]) == bytes(range(6, 19))
        assert cfs[1][7] == 0xAA
        pump.wait_until(lambda: echo.counters.tx_messages == 1, "the message sent")

        pump.call(lambda: echo.send(bytes(range(20)), pump.now))
        recv_drive(bus)
        for _ in range(17):
            send_raw(bus, bytes([0x31, 0, 0]))
        pump.wait_until(lambda: echo.counters.tx_aborted == 1, "abandoned after 16 WAITs")


def test_flow_control_overflow_from_the_tester_abandons_the_message(boot: bootcore.BootLib) -> None:
    echo = Echo(boot, echo=False)
    with running(echo) as (pump, channel), raw_bus(channel) as bus:
        pump.call(lambda: echo.send(bytes(range(20)), pump.now))
        recv_drive(bus)
        send_raw(bus, bytes([0x32, 0, 0]))
        pump.wait_until(lambda: echo.counters.tx_aborted == 1, "the overflow")
        assert not echo.lib.hdc_isotp_tx_busy(echo.tp)


def test_functional_requests_are_single_frames_in_their_own_buffer(boot: bootcore.BootLib) -> None:
    """A functional TesterPresent in the middle of a physical transfer breaks neither; a
    functional first frame is not answered (no FC) and is ignored."""
    echo = Echo(boot, echo=False)
    with running(echo) as (pump, channel), raw_bus(channel) as bus:
        send_raw(bus, bytes([0x10, 10, 1, 2, 3, 4, 5, 6]))
        recv_drive(bus)
        send_raw(bus, bytes([0x02, 0x3E, 0x80]), FUNC)
        send_raw(bus, bytes([0x21, 7, 8, 9, 10]))
        pump.wait_until(lambda: echo.tp.rx_state == 2 and echo.tp.func_ready, "both messages")
        assert pump.call(echo.take) == (bytes(range(1, 11)), False)
        assert pump.call(echo.take) == (bytes([0x3E, 0x80]), True)
        before = len(pump.drive_frames())
        send_raw(bus, bytes([0x10, 10, 1, 2, 3, 4, 5, 6]), FUNC)
        pump.wait_until(lambda: echo.counters.rx_ignored == 1, "the functional FF ignored")
        assert len(pump.drive_frames()) == before


def test_a_request_arriving_before_the_last_was_taken_is_dropped(boot: bootcore.BootLib) -> None:
    echo = Echo(boot, echo=False)
    with running(echo) as (pump, channel), raw_bus(channel) as bus:
        send_raw(bus, bytes([0x02, 0x22, 0x01]))
        send_raw(bus, bytes([0x02, 0x22, 0x02]))
        pump.wait_until(lambda: echo.counters.rx_dropped == 1, "the second dropped")
        assert pump.call(echo.take) == (bytes([0x22, 0x01]), False)


@pytest.mark.parametrize("cfg_change", [
    {"rx_cap": 0}, {"rx_cap": 4096}, {"rx_id": 0x800}, {"tx_id": REQ}, {"func_id": RESP},
])
def test_init_refuses_an_unusable_configuration(boot: bootcore.BootLib, cfg_change: dict[str, int]) -> None:
    ffi, lib = boot.ffi, boot.lib
    buf = ffi.new("uint8_t[8]")
    cfg = ffi.new("hdc_isotp_config *")
    cfg.rx_id, cfg.tx_id, cfg.func_id, cfg.rx_buf, cfg.rx_cap = REQ, RESP, FUNC, buf, 8
    tp = ffi.new("hdc_isotp *")
    assert lib.hdc_isotp_init(tp, cfg)
    for k, v in cfg_change.items():
        setattr(cfg, k, v)
    assert not lib.hdc_isotp_init(tp, cfg)
