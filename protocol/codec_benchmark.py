"""Frames per second of the host codec against the cantools path it replaced, on the frames of
one bench cycle, in one run (hil/experiments/benchmark.py prints the figures):

    .venv/bin/python -m protocol.codec_benchmark

Paths measured, each encoding the cycle's frames with one Protocol and decoding them, E2E
checked, with another:
- "generated, positional": Protocol.encoder(name)(*values) and Protocol.decode_values(msg),
  the bench's hot path (no dicts);
- "generated, dict": Protocol.encode(name, mapping) and Protocol.decode(msg) -> Received;
- "cantools": what protocol/codec.py did before issue 11 -- the same value checks, then
  cantools' Message.encode(strict=True) and autosar.end_to_end.apply_profile2_crc, and on
  receive check_profile2_crc, the receiver's counter bookkeeping (today's E2EReceiver, which
  also runs the table CRC: ~0.3 us more, but its enum tests are ~0.7 us cheaper than they were,
  so the old path was a little slower than measured here), Message.decode_simple and the
  Received it returned.

Each figure is the best of `repeats` runs, timed in CPU time of this process (time.process_time)
so that other processes on a shared machine distort it less than wall time would. Nothing
here asserts a speed: the figures are printed, never tested.
"""
from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import can
from cantools.autosar.end_to_end import apply_profile2_crc, check_profile2_crc
from cantools.database.can import Database

from protocol.codec import FrameRejected, Protocol, Received
from protocol.dbc import COUNTER_RANGE, E2E_SIGNALS, e2e_config, load_database
from protocol.e2e import CYCLE_MODULUS, CycleClock, E2EReceiver, cycle_fold
from protocol.frame_layout import check_value

# The frames of one 1 ms bench cycle (a task cycle: FORCE_MEAS, TASK_SETPOINT and DRIVE_STATUS
# are sent every 10th cycle, the rest every cycle), with typical values.
CYCLE_FRAMES: tuple[tuple[str, dict[str, float | int]], ...] = (
    ("JOINT1_MEAS", {"position": 0.523599, "velocity": -1.23456}),
    ("JOINT2_MEAS", {"position": -1.047198, "velocity": 0.98765}),
    ("FORCE_MEAS", {"fx": 12.3456, "fy": -4.5678}),
    ("TASK_SETPOINT", {"force_axes": 2, "f_d": 10.0, "v_d": 0.05}),
    ("SYNC", {"cycle": 1234}),
    ("TORQUE_CMD", {"drive_state": 2, "cycle": 1234, "tau1": 1.52, "tau2": -0.34}),
    ("DRIVE_STATUS", {"drive_state": 2, "fault_bits": 0, "e2e_errors": 0,
                      "deadline_misses": 0, "joint_tick_time": 12.3}),
)


@dataclass(frozen=True)
class CodecFigures:
    """One codec path: frames encoded and decoded per second over the cycle's frames."""

    path: str
    encode_frames_per_s: float
    decode_frames_per_s: float
    frames_per_cycle: int

    @property
    def cycle_us(self) -> float:
        """Time to encode and decode the frames of one cycle, microseconds."""
        per_frame = 1.0 / self.encode_frames_per_s + 1.0 / self.decode_frames_per_s
        return per_frame * self.frames_per_cycle * 1e6


HOT_PATH = "generated, positional"
REFERENCE = "cantools"


@dataclass(frozen=True)
class CodecSpeed:
    """The figures of every path; `speedup` compares a path with the cantools one. The four
    *_fps properties are the hot path (encoder()/decode_values) and the cantools path."""

    frames: tuple[str, ...]
    figures: tuple[CodecFigures, ...]

    def path(self, name: str) -> CodecFigures:
        return next(f for f in self.figures if f.path == name)

    @property
    def encode_fps(self) -> float:
        return self.path(HOT_PATH).encode_frames_per_s

    @property
    def decode_fps(self) -> float:
        return self.path(HOT_PATH).decode_frames_per_s

    @property
    def reference_encode_fps(self) -> float:
        return self.path(REFERENCE).encode_frames_per_s

    @property
    def reference_decode_fps(self) -> float:
        return self.path(REFERENCE).decode_frames_per_s

    def speedup(self, name: str = HOT_PATH) -> float:
        """cantools' cycle time over the path's: encode and decode together."""
        return self.path(REFERENCE).cycle_us / self.path(name).cycle_us

    def format(self) -> str:
        lines = [f"codec, frames of one bench cycle: {', '.join(self.frames)}",
                 f"{'path':<24} {'encode frames/s':>16} {'decode frames/s':>16} "
                 f"{'cycle us':>9} {'speed-up':>9}"]
        for f in self.figures:
            lines.append(f"{f.path:<24} {f.encode_frames_per_s:>16,.0f} "
                         f"{f.decode_frames_per_s:>16,.0f} {f.cycle_us:>9.1f} "
                         f"{self.speedup(f.path):>8.1f}x")
        return "\n".join(lines)


class _CantoolsPath:
    """The per-frame work of the cantools codec, for comparison only. Cycle-bound frames carry
    the cycle after the last SYNC (counter, carried cycle, the CRC's fold), as the codec's."""

    def __init__(self, db: Database) -> None:
        self.db = db
        self.counters = {m.name: 0 for m in db.messages}
        self.configs = {m.name: e2e_config(m) for m in db.messages}
        self.data_ids = {m.name: e2e_config(m).data_ids for m in db.messages}
        self.clock = CycleClock()
        self.receivers = {m.name: E2EReceiver(e2e_config(m), clock=self.clock)
                          for m in db.messages}

    def encode(self, name: str, signals: dict[str, float | int]) -> can.Message:
        message = self.db.get_message_by_name(name)
        cfg = self.configs[name]
        carried = {"cycle": self.clock.cycle} if cfg.cycle_stamp_byte else {}
        signals = {**signals, **carried}
        wanted = [s.name for s in message.signals if s.name not in E2E_SIGNALS]
        if [n for n in wanted if n not in signals] or [n for n in signals if n not in wanted]:
            raise AssertionError(f"{name}: wrong signals")
        values: dict[str, float | int] = {"crc": 0, "counter": 0}
        for signal in message.signals:
            if signal.name not in E2E_SIGNALS:
                values[signal.name] = check_value(message, signal, signals[signal.name])
        frame = bytearray(message.encode(values, strict=True))
        counter = self.clock.cycle & 0x0F if cfg.cycle_bound else self.counters[name]
        fold = cycle_fold(self.clock.cycle) if cfg.cycle_bound else 0
        frame[1] = (frame[1] & 0xF0) | counter
        payload = apply_profile2_crc(bytes(frame), self.data_ids[name][counter] ^ fold)
        assert payload is not None
        self.counters[name] = (counter + 1) % COUNTER_RANGE
        if name == "SYNC":      # the cycle master closed this cycle: the next one's frames
            self.clock.cycle = (int(signals["cycle"]) + 1) % CYCLE_MODULUS
        return can.Message(arbitration_id=message.frame_id, data=bytes(payload),
                           dlc=len(payload), is_extended_id=False)

    def decode(self, msg: can.Message) -> Received:
        message = self.db.get_message_by_frame_id(msg.arbitration_id)
        data = bytes(msg.data)[:msg.dlc]
        cfg = self.configs[message.name]
        fold = cycle_fold(self.clock.cycle) if cfg.cycle_bound else 0
        if len(data) != message.length or not check_profile2_crc(
                data, self.data_ids[message.name][data[1] & 0x0F] ^ fold):
            raise FrameRejected(message.name, None, "bad frame")
        status = self.receivers[message.name].check(data)
        if not status.usable:
            raise FrameRejected(message.name, status, status.name)
        signals: dict[str, float | int] = {}
        for key, value in message.decode_simple(data, decode_choices=False).items():
            if key in E2E_SIGNALS:
                continue
            assert isinstance(value, (int, float)) and math.isfinite(value)
            signals[key] = value
        if message.name == "TORQUE_CMD":    # cycle k answered: the frames of k + 1 are next
            self.clock.cycle = (int(signals["cycle"]) + 1) % CYCLE_MODULUS
        return Received(message.name, signals, data[1] & 0x0F, status)


# A path is two factories, called before each timed run so that every run starts with fresh E2E
# states: one returns a function encoding the planned frames, the other a function decoding a
# list of frames. Each of those loops over the frames itself, so the figures hold the codec's
# calls and not a harness call per frame; setting up (a Protocol, the value rows) is not timed.
Encoding = Callable[[], list[can.Message]]
Decoding = Callable[[list[can.Message]], object]


def _best_time(make_run: Callable[[], Callable[[], object]], repeats: int) -> float:
    """CPU seconds of the fastest of `repeats` runs, each made fresh by `make_run`."""
    best = math.inf
    for _ in range(repeats):
        run = make_run()
        start = time.process_time()
        run()
        best = min(best, time.process_time() - start)
    return best


def _measure(path: str, make_encoding: Callable[[], Encoding],
             make_decoding: Callable[[], Decoding], frames_per_cycle: int,
             repeats: int) -> CodecFigures:
    sent = make_encoding()()

    def decode_run() -> Callable[[], object]:
        decode = make_decoding()
        return lambda: decode(sent)

    encode_s = _best_time(make_encoding, repeats)
    decode_s = _best_time(decode_run, repeats)
    return CodecFigures(path, len(sent) / encode_s, len(sent) / decode_s, frames_per_cycle)


def _each(decode: Callable[[can.Message], object]) -> Decoding:
    def run(sent: list[can.Message]) -> None:
        for msg in sent:
            decode(msg)
    return run


def codec_speed(cycles: int = 2000, repeats: int = 5,
                  frames: Sequence[tuple[str, dict[str, float | int]]] = CYCLE_FRAMES,
                  ) -> CodecSpeed:
    """Encode and decode `cycles` bench cycles on each path (the cantools path a fifth of
    them), best of `repeats`; about 2 s."""
    db = load_database()
    names = tuple(name for name, _ in frames)
    # cycle after cycle: SYNC and TORQUE_CMD carry the cycle's number, and the cycle-bound
    # frames the one the codec's clock follows from them
    plan = [(name, {**values, "cycle": k % CYCLE_MODULUS} if "cycle" in values else values)
            for k in range(cycles) for name, values in frames]
    short_plan = plan[:max(1, cycles // 5) * len(frames)]

    def positional() -> Encoding:
        proto = Protocol(db)
        encoders = {n: proto.encoder(n) for n in names}
        rows = [(encoders[n], tuple(v[s] for s in encoders[n].signal_names)) for n, v in plan]
        return lambda: [encode(*row) for encode, row in rows]

    def as_dicts() -> Encoding:
        encode = Protocol(db).encode
        return lambda: [encode(n, v) for n, v in plan]

    def with_cantools() -> Encoding:
        encode = _CantoolsPath(db).encode
        return lambda: [encode(n, v) for n, v in short_plan]

    figures = (
        _measure(HOT_PATH, positional, lambda: _each(Protocol(db).decode_values),
                 len(frames), repeats),
        _measure("generated, dict", as_dicts, lambda: _each(Protocol(db).decode),
                 len(frames), repeats),
        _measure(REFERENCE, with_cantools, lambda: _each(_CantoolsPath(db).decode),
                 len(frames), repeats),
    )
    return CodecSpeed(frames=names, figures=figures)


if __name__ == "__main__":
    print(codec_speed().format())
