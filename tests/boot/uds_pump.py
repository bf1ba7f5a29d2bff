"""A frame pump between a python-can virtual bus and the C ISO-TP / UDS code in-process, on a
simulated millisecond clock.

The C side never sees wall time: the pump's clock stands still unless a test advances it
(`advance`), or, with `auto_advance`, by 1 ms whenever the C side has a frame it may send only
later (its peer's STmin). So no timer of the C side (N_Bs, N_Cr, S3, the security delays) can
expire because the machine is slow, and the tests that need one to expire say so.

The tester side (python can-isotp, udsoncan) runs in real time on its own bus object of the
same virtual channel; its timeouts are set generously, as hang guards only.
"""
from __future__ import annotations

import itertools
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

import can
import pytest
import udsoncan
from udsoncan.client import Client
from udsoncan.connections import PythonIsoTpConnection

from host.flash import uds_link

HANG_GUARD_S = 20.0
# can-isotp's own timers run on wall time: hang guards only (the C side's are simulated)
TESTER_PARAMS: dict[str, Any] = {"rx_flowcontrol_timeout": 20000, "rx_consecutive_frame_timeout": 20000}

_channels = itertools.count()


def new_channel() -> str:
    return f"hdc-uds-test-{time.monotonic_ns()}-{next(_channels)}"


@dataclass(frozen=True)
class Logged:
    """A frame on the bus as the pump saw it, with the simulated time."""
    ms: int
    id: int
    data: bytes
    from_drive: bool


class FramePump:
    """Runs `receive(frame, now)`, `poll(now)`, `pop(now, out)` of a C object against a bus.

    receive/poll/pop are the C functions bound to their object (hdc_boot_uds_*, hdc_app_uds_*,
    or a bare ISO-TP's echo). waiting(): true while the C side holds a frame it may send only
    later (used by auto_advance)."""

    def __init__(self, ffi: Any, bus: can.BusABC, receive: Callable[[Any, int], Any],
                 poll: Callable[[int], None], pop: Callable[[int, Any], bool],
                 waiting: Callable[[], bool] | None = None, auto_advance: bool = False,
                 start_ms: int = 0) -> None:
        self.ffi = ffi
        self.bus = bus
        self._receive, self._poll, self._pop = receive, poll, pop
        self._waiting = waiting
        self.auto_advance = auto_advance
        self.now = start_ms
        self.lock = threading.RLock()
        self.log: list[Logged] = []
        self.drop_next_answer = 0        # lose the drive's next n answers (not its flow control)
        self._frame = ffi.new("hdc_isotp_frame *")
        self._out = ffi.new("hdc_isotp_frame *")
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="frame-pump", daemon=True)
        self.error: BaseException | None = None

    def start(self) -> FramePump:
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(timeout=HANG_GUARD_S)
        if self.error is not None:
            raise self.error

    def _run(self) -> None:
        try:
            while not self._stop.is_set():
                msg = self.bus.recv(timeout=0.002)
                with self.lock:
                    if msg is not None and not msg.is_error_frame and not msg.is_extended_id:
                        self._feed(msg)
                    self._step()
        except BaseException as exc:   # surfaced by stop()
            self.error = exc

    def _feed(self, msg: can.Message) -> None:
        f = self._frame
        f.id = msg.arbitration_id
        f.dlc = min(len(msg.data), 8)
        self.ffi.memmove(f.data, bytes(msg.data[:8]), f.dlc)
        self.log.append(Logged(self.now, msg.arbitration_id, bytes(msg.data), False))
        self._receive(f, self.now)

    def _step(self) -> None:
        self._poll(self.now)
        while self._pop(self.now, self._out):
            data = bytes(self.ffi.buffer(self._out.data, self._out.dlc))
            self.log.append(Logged(self.now, self._out.id, data, True))
            if self.drop_next_answer > 0 and data[0] >> 4 != 3:
                self.drop_next_answer -= 1
                continue
            self.bus.send(can.Message(arbitration_id=self._out.id, data=data, is_extended_id=False))
        if self.auto_advance and self._waiting is not None and self._waiting():
            self.now += 1

    def advance(self, ms: int) -> None:
        """Let ms of simulated time pass (in 1 ms steps, so every timer sees each tick)."""
        with self.lock:
            for _ in range(ms):
                self.now += 1
                self._step()

    def call(self, fn: Callable[[], Any]) -> Any:
        """Run fn while the pump is held (to read or change the C object safely)."""
        with self.lock:
            return fn()

    def drive_frames(self) -> list[Logged]:
        with self.lock:
            return [f for f in self.log if f.from_drive]

    def clear_log(self) -> None:
        with self.lock:
            self.log.clear()

    def wait_until(self, cond: Callable[[], bool], what: str) -> None:
        deadline = time.monotonic() + HANG_GUARD_S
        while time.monotonic() < deadline:
            with self.lock:
                if cond():
                    return
            time.sleep(0.002)
        raise AssertionError(f"hang guard: {what} did not happen within {HANG_GUARD_S} s")


def hang_guard_config(service_key: Any = None) -> Any:
    """The drive's client config with wall-clock timeouts as hang guards only: P2 and P2* are
    not the server's 50 ms / 5 s here (the thread scheduling of a busy test machine is not
    what these tests measure); the C side's own timers run on the pump's simulated clock."""
    cfg = uds_link.client_config(service_key=service_key, request_timeout=HANG_GUARD_S)
    cfg["use_server_timing"] = False
    cfg["p2_timeout"] = HANG_GUARD_S
    cfg["p2_star_timeout"] = HANG_GUARD_S
    return cfg


@contextmanager
def uds_tester(channel: str, service_key: Any = None) -> Iterator[tuple[Client, PythonIsoTpConnection]]:
    """A udsoncan Client over python can-isotp on its own bus of the channel."""
    bus = can.Bus(interface="virtual", channel=channel)
    try:
        conn = uds_link.connection(bus, params=TESTER_PARAMS)
        with Client(conn, config=hang_guard_config(service_key)) as client:
            yield client, conn
    finally:
        bus.shutdown()


def raw_request(conn: PythonIsoTpConnection, payload: bytes, timeout_s: float = HANG_GUARD_S) -> bytes:
    """Send bytes as a request and return the next answer that is not a 0x78."""
    conn.empty_rxqueue()
    conn.send(payload)
    while True:
        answer = conn.wait_frame(timeout=timeout_s, exception=True)
        assert answer is not None
        if not (len(answer) == 3 and answer[0] == 0x7F and answer[2] == 0x78):
            return answer


def expect_silence(conn: PythonIsoTpConnection, payload: bytes, pump: FramePump) -> None:
    """The single-frame request gets no answer. The pump feeds a frame and runs its poll and
    pops in one held pass, so once the request is in its log any answer is in it too."""
    conn.empty_rxqueue()
    before = len(pump.log)
    conn.send(payload)
    pump.wait_until(lambda: any(not f.from_drive for f in pump.log[before:]), "the request's arrival")
    with pump.lock:
        after = pump.log[before:]
    assert not any(f.from_drive for f in after), after
    assert conn.wait_frame(timeout=0.05, exception=False) is None


def refusal_code(call: Callable[[], Any]) -> int:
    """The NRC of the negative response `call` must get (the test fails if it gets none)."""
    with pytest.raises(udsoncan.exceptions.NegativeResponseException) as e:
        call()
    return int(e.value.response.code)
