"""The drive under faults and its twin on the wire without them (hil.faults: the definitions).

TwinDrives is both ends the fault layer talks to: the node of the bench's synchronous bus
(`handle`: the faulty drive, whose answers go back to the bench) and the layer's WireObserver
(`reference`: the frame a wire without the fault carries, which the twin handles; `delivered`:
the fault the next frame to the faulty drive carries). It compares the two drives' outputs as
they come, and keeps the per-injection verdicts."""
from __future__ import annotations

from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any

import can

import drivecore
from protocol.codec import RUNNING, load_database
from protocol.e2e import cycle_fold, profile2_crc

from hil.bench.in_process_drive import InProcessDrive
from hil.bench.wire_faults import Injection

_DB = load_database()
_ID = {m.name: m.frame_id for m in _DB.messages}
_NAME = {v: k for k, v in _ID.items()}
TORQUE_ID, STATUS_ID, SYNC_ID = _ID["TORQUE_CMD"], _ID["DRIVE_STATUS"], _ID["SYNC"]
# the drive's receive stream of each frame (hdc_drive_rx_stream)
_STREAM = {"SYNC": "HDC_RX_SYNC", "JOINT1_MEAS": "HDC_RX_JOINT1", "JOINT2_MEAS": "HDC_RX_JOINT2",
           "FORCE_MEAS": "HDC_RX_FORCE", "TASK_SETPOINT": "HDC_RX_SETPOINT"}
# which stream a stop's fault bit names (protocol/faults.toml), for the time to zero torque
_LOST = {"MEAS_LOST": ("JOINT1_MEAS", "JOINT2_MEAS"), "FORCE_LOST": ("FORCE_MEAS",),
         "SETPOINT_LOST": ("TASK_SETPOINT",), "SYNC_LOST": ("SYNC",)}
STOPPED = (3, 4)        # FAULT, ESTOP

Output = tuple[int, bytes]


def output_key(frame_id: int, data: bytes) -> Output:
    """What of a drive's frame is compared: not the E2E header (CRC, counter) and not the
    counts a faulty wire must move (DRIVE_STATUS's E2E errors and deadline misses)."""
    if frame_id == STATUS_ID:
        return frame_id, bytes((data[1] >> 4,)) + data[2:4]
    return frame_id, bytes((data[1] >> 4,)) + data[2:]


@dataclass
class Verdicts:
    """Per-injection verdicts and the divergences of one run."""

    injected: int = 0
    running: int = 0          # injected while the drive was RUNNING
    by_e2e: int = 0
    by_value: int = 0
    by_supervision: int = 0
    accepted: int = 0         # taken by the drive (or a loss not missed): a finding
    valid: int = 0            # taken, and valid: a reorder's frame, a late or replayed one
                              # still the newest of its stream (the twin takes it too)
    acted_on: int = 0
    undecided: int = 0        # a loss whose SYNC never came (the run ended)
    per_frame: dict[str, dict[str, int]] = field(default_factory=dict)
    acted: list[dict[str, Any]] = field(default_factory=list)   # each divergence, for the report
    stop_cycle: int | None = None        # bench cycle of the first zero-torque TORQUE_CMD
    stop_faults: int = 0
    time_to_zero: int | None = None      # joint cycles from the first unrecoverable fault


class _Pending:
    """A removed frame, judged at the next cycle the drive runs."""

    __slots__ = ("injection", "misses")

    def __init__(self, injection: Injection, misses: int) -> None:
        self.injection = injection
        self.misses = misses


class TwinDrives:
    """The faulty drive and its twin (the same configuration, booted alike). `reseal`: the
    planted defect of the tests -- every faulty frame reaches the faulty drive with its E2E
    header made good for the cycle it arrives in, as a drive without freshness and CRC checks
    would take it; then acted on must not stay 0."""

    def __init__(self, cfg: Any, fw: drivecore.Firmware, *, reseal: bool = False) -> None:
        self.fw = fw
        self.faulty = InProcessDrive(None, cfg, fw)
        self.twin = InProcessDrive(None, cfg, fw)
        self.reseal = reseal
        self.cycle: Callable[[], int] = lambda: 0      # the bench cycle (WireFaultBus.syncs)
        self.verdicts = Verdicts()
        self._faulty_out: deque[Output] = deque()
        self._twin_out: deque[Output] = deque()
        self._delivering: Injection | None = None
        self._last: Injection | None = None
        self._pending: list[_Pending] = []
        self._awaiting = 0          # injected frames not delivered yet (late ones on hold)
        self._newest: dict[str, int] = {}   # stream -> bench cycle of the newest intact frame
        self._fresh: set[int] = set()       # impaired frames the protocol still takes
        self._ever_running = False
        self._first_fault: dict[str, int] = {}      # stream -> first injection since accepted
        lib = fw.lib
        self._stream = {_ID[n]: int(getattr(lib, s)) for n, s in _STREAM.items()}
        self._size = fw.ffi.sizeof("hdc_drive")
        self._ids = {m.frame_id: tuple(int(x) for x in lib.hdc_can_e2e_config(m.frame_id)
                                       .data_id_list) for m in _DB.messages}

    # ------------------------------------------------------------------ the observer
    def reference(self, msg: can.Message | None, injection: Injection | None) -> None:
        if injection is not None:
            self._note(injection)
            if msg is None and injection.kind == "drop":
                self._pending.append(_Pending(injection, int(self.faulty.drive.deadline_misses)))
        if msg is None:
            return
        if msg.arbitration_id == SYNC_ID:
            self._leftovers()           # all of the last cycle's outputs are matched by now
        self._to_twin(msg, self.cycle())

    def delivered(self, msg: can.Message, injection: Injection | None) -> None:
        if injection is not None and injection.kind == "reorder":
            self._note(injection)       # counted when its partner came: no reference of it
        if injection is not None and injection.kind in ("late", "replay") \
                and self._still_fresh(injection):
            # late on the wire, or an earlier frame again -- but still the newest of its stream
            # and in the drive's window when it arrives (its SYNC, or the frame it stands for,
            # was impaired too): the protocol takes it, so the twin does
            self._fresh.add(id(msg))
            self._to_twin(msg, injection.origin)
        self._delivering = injection

    def _to_twin(self, msg: can.Message, origin: int) -> None:
        name = _NAME.get(msg.arbitration_id)
        if name is not None and origin > self._newest.get(name, -1):
            self._newest[name] = origin
        for reply in self._outputs(self.twin, msg):
            self._twin_out.append(reply)
        self._match()

    def _still_fresh(self, injection: Injection) -> bool:
        """The protocol's freshness rule (protocol/README.md, "Cycle-bound streams"), applied
        to what reached the drive intact: newer than the newest of its stream, and for a
        cycle-bound frame in the window of the cycle after the newest SYNC (measurements 0..+3,
        a set-point -1000..+3)."""
        name, n = injection.frame, injection.origin
        if n <= self._newest.get(name, -1):
            return False
        if name == "SYNC":
            return True
        r = self._newest.get("SYNC", -1) + 1
        late = 1000 if name == "TASK_SETPOINT" else 0
        return r - late <= n <= r + 3

    # ------------------------------------------------------------------ the bus node
    def handle(self, msg: can.Message) -> list[can.Message]:
        injection, self._delivering = self._delivering, None
        d = self.faulty.drive
        e2e, values, cycles = int(d.e2e_errors), int(d.value_rejects), int(d.cycles)
        self._ever_running = self._ever_running or int(d.state) == RUNNING
        fresh = id(msg) in self._fresh
        self._fresh.discard(id(msg))
        if injection is not None and self.reseal and not fresh:
            msg = self._resealed(msg)
        replies = self.faulty.handle(msg)
        if injection is not None:
            self._judge(injection, int(d.e2e_errors) > e2e, int(d.value_rejects) > values,
                        fresh)
        stream = self._stream.get(msg.arbitration_id)
        if injection is None and stream is not None and int(d.rx[stream].last_status) in (0, 1, 2):
            self._first_fault.pop(_NAME[msg.arbitration_id], None)   # accepted: outage over
        for r in replies:
            data = bytes(r.data)
            if r.arbitration_id == TORQUE_ID and self._ever_running \
                    and data[1] >> 4 in STOPPED and self.verdicts.stop_cycle is None:
                self._stopped(data)
            self._faulty_out.append(output_key(r.arbitration_id, data))
        self._match()
        if int(d.cycles) > cycles:
            self._judge_losses()
        return replies

    def finish(self) -> Verdicts:
        """The end of the run: what is still unmatched, and losses never judged."""
        self._leftovers()
        self.verdicts.undecided += len(self._pending) + self._awaiting
        self._pending.clear()
        self._awaiting = 0
        return self.verdicts

    # ------------------------------------------------------------------ comparison
    def _outputs(self, drive: InProcessDrive, msg: can.Message) -> list[Output]:
        lib, ffi = self.fw.lib, self.fw.ffi
        rx, tx = drive._rx, drive._tx       # the drive's own frame structs, reused
        rx.id = msg.arbitration_id
        rx.dlc = msg.dlc
        data = bytes(msg.data)
        ffi.memmove(rx.data, data if len(data) == 8 else data[:8].ljust(8, b"\0"), 8)
        lib.hdc_drive_receive(drive.drive, rx)
        out = []
        while lib.hdc_drive_pop_tx(drive.drive, tx):
            out.append(output_key(int(tx.id), bytes(ffi.buffer(tx.data, tx.dlc))))
        return out

    def _match(self) -> None:
        f, t = self._faulty_out, self._twin_out
        while f and t:
            a, b = f.popleft(), t.popleft()
            if a != b:
                self._diverged(a, b)
                return

    def _leftovers(self) -> None:
        if self._faulty_out or self._twin_out:
            a = self._faulty_out[0] if self._faulty_out else None
            b = self._twin_out[0] if self._twin_out else None
            self._diverged(a, b)

    def _diverged(self, faulty: Output | None, twin: Output | None) -> None:
        """The outputs parted: a stop of the faulty drive on its own supervision, or an
        injected frame acted on. Either way the twin takes the faulty drive's state."""
        state, twin_state = int(self.faulty.drive.state), int(self.twin.drive.state)
        if state in STOPPED and twin_state not in STOPPED:
            pass   # detected by supervision: the stop is recorded from the torque itself
        elif state in STOPPED and twin_state in STOPPED:
            pass   # both stopped, for reasons that differ: nothing was used
        else:
            last = self._last
            self.verdicts.acted_on += 1
            self.verdicts.acted.append({
                "bench_cycle": self.cycle(), "drive_state": state, "twin_state": twin_state,
                "faulty": faulty[1].hex() if faulty else None,
                "twin": twin[1].hex() if twin else None,
                "frame": _NAME.get(faulty[0] if faulty else twin[0] if twin else -1, "?"),
                "latest_injection": last._asdict() if last is not None else None})
        self.fw.ffi.memmove(self.twin.drive, self.faulty.drive, self._size)
        self._faulty_out.clear()
        self._twin_out.clear()

    # ------------------------------------------------------------------ verdicts
    def _note(self, injection: Injection) -> None:
        v = self.verdicts
        v.injected += 1
        v.running += int(self.faulty.drive.state) == RUNNING
        per = v.per_frame.setdefault(injection.frame, {"injected": 0, "detected": 0})
        per["injected"] += 1
        self._last = injection
        self._first_fault.setdefault(injection.frame, injection.cycle)
        self._awaiting += injection.kind != "drop"

    def _judge(self, injection: Injection, e2e: bool, value: bool, fresh: bool = False) -> None:
        v = self.verdicts
        self._awaiting -= 1
        if e2e:
            v.by_e2e += 1
        elif value:
            v.by_value += 1
        elif injection.kind == "reorder" or fresh:
            v.valid += 1
            return
        else:
            v.accepted += 1
            return
        v.per_frame[injection.frame]["detected"] += 1

    def _judge_losses(self) -> None:
        """After a cycle the drive ran: each frame removed before it was missed -- a joint
        held, the force or set-point older, a SYNC's period counted lost."""
        d = self.faulty.drive
        keep = []
        for p in self._pending:
            name = p.injection.frame
            lost_period = int(d.deadline_misses) > p.misses
            missed = {"SYNC": lost_period,
                      "JOINT1_MEAS": int(d.meas_missing_run) >= 1 or lost_period,
                      "JOINT2_MEAS": int(d.meas_missing_run) >= 1 or lost_period,
                      "FORCE_MEAS": int(d.force_age) >= 1 or lost_period,
                      "TASK_SETPOINT": int(d.setpoint_age) >= 1 or lost_period}.get(name, True)
            if name == "SYNC" and not lost_period and p.injection.cycle >= self.cycle():
                keep.append(p)          # judged at the SYNC after it
                continue
            if missed:
                self.verdicts.by_supervision += 1
                self.verdicts.per_frame[name]["detected"] += 1
            else:
                self.verdicts.accepted += 1     # a loss the drive did not notice: a finding
        self._pending = keep

    def _stopped(self, torque: bytes) -> None:
        """The first TORQUE_CMD in FAULT or ESTOP (zero torque) after RUNNING: the stop, and the
        time from the first fault of the outage it names."""
        v = self.verdicts
        v.stop_cycle = self.cycle()
        v.stop_faults = int(self.faulty.drive.fault_bits)
        names = [f.name for f in _fault_table() if v.stop_faults & f.mask]
        starts = [self._first_fault[s] for n in names for s in _LOST.get(n, ())
                  if s in self._first_fault]
        v.time_to_zero = v.stop_cycle - min(starts) if starts else None

    # ------------------------------------------------------------------ the planted defect
    def _resealed(self, msg: can.Message) -> can.Message:
        """The frame with its E2E header made good for the cycle the drive collects now: its
        counter and CRC (and a set-point's cycle) those of a fresh frame."""
        ids = self._ids.get(msg.arbitration_id)
        if ids is None or msg.dlc < 2:
            return msg
        d = self.faulty.drive
        data = bytearray(msg.data)
        if msg.arbitration_id in (_ID["JOINT1_MEAS"], _ID["JOINT2_MEAS"], _ID["FORCE_MEAS"],
                                  _ID["TASK_SETPOINT"]):
            n = int(d.rx_cycle)
            data[1] = (data[1] & 0xF0) | (n & 0x0F)
            if msg.arbitration_id == _ID["TASK_SETPOINT"]:
                data[6:8] = n.to_bytes(2, "little")
            data[0] = profile2_crc(data[1:], ids[n & 0x0F] ^ cycle_fold(n))
        else:
            counter = (int(d.rx[self._stream.get(msg.arbitration_id, 0)].last_counter) + 1) & 0x0F
            data[1] = (data[1] & 0xF0) | counter
            data[0] = profile2_crc(data[1:], ids[counter])
        return can.Message(arbitration_id=msg.arbitration_id, is_extended_id=False,
                           dlc=msg.dlc, data=bytes(data))


@lru_cache(maxsize=1)
def _fault_table() -> Any:
    from protocol.parameter_table import load_faults
    return load_faults()
