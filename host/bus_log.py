"""A recorded bus log -> decoded time series of every hdc.dbc signal, plus what the bus carried.

    log = read_bus_log("run.blf")            # any format python-can's can.LogReader reads
    t, f_d = log.series("TASK_SETPOINT", "f_d")
    log.frames_by_message["TORQUE_CMD"], log.rejects_by_status, log.state_changes

Every frame goes through protocol.codec.Protocol.decode, so the E2E check (CRC, alive counter,
length) is the same as live: a rejected frame is counted under its E2E status (a non-finite
value under "NON_FINITE") and its signals are not used. Times are seconds since the first frame
of the log (any frame, whatever its ID). Given the drive's joint period
(``read_bus_log(path, joint_period_s=0.001)``) they are on the drive's clock: each frame gets the
time of its joint cycle, counted by SYNC's cycle number (on_drive_clock), so a run recorded on a
slow or busy machine has the same time axis as on a fast one; without it, or in a log with no
SYNC, they are the frame timestamps as recorded (wall clock).

Drive-state names come from the DBC's value table of ``drive_state`` and fault-bit names from
protocol/faults.toml (which the drive's ``hdc_drive_fault`` enum is generated from).

Bus load is the worst-case bit count of protocol.bus_budget.worst_case_bits (classic frame,
11-bit ID, worst-case stuffing, interframe space) summed over every data or remote frame in
the log, over the bit rate of the DBC times the log's duration. Frames with 29-bit IDs are
counted with the same rule (an under-estimate; hdc.dbc uses 11-bit IDs only); CAN FD and
error frames are not counted.
"""
from __future__ import annotations

import copy
import dataclasses
import math
from collections import Counter
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

import can
import numpy as np
from cantools.database.can import Database

from protocol.bus_budget import worst_case_bits
from protocol.parameter_table import FAULTS_PATH, load_faults
from protocol.codec import CLOCK_STEPS, FrameRejected, Protocol, ProtocolError, load_database
from protocol.dbc import SYNC_MODULUS, e2e_config

DRIVE_NODE = "DRIVE"
STATE_SIGNAL = "drive_state"
STATE_SOURCES = ("DRIVE_STATUS", "TORQUE_CMD")   # frames that carry the drive state
STATUS_MESSAGE = "DRIVE_STATUS"
HELD_MESSAGES = ("TASK_SETPOINT",)               # the drive holds the last one it took
# how far (cycles) the drive's frames may land from the cycle they name and still be timed by
# it (on_drive_clock); beyond it the name is a corrupted frame's, and where it landed counts
DRIVE_CLOCK_SLIP = 16
NON_FINITE = "NON_FINITE"                         # reject key of a frame with a NaN/inf value
# Timestamps are seconds (a Unix time or since the recording started). Beyond 2^32 s (the year
# 2106 as a Unix time) a float64 no longer resolves a microsecond, and the frames of one cycle
# would share an instant: such a log is refused, as are NaN and infinite stamps.
MAX_TIMESTAMP_S = float(2**32)

__all__ = [
    "BusLogError", "LogFileNotFound", "UnsupportedLogFormat", "NoDriveFrames", "BadTimestamp",
    "Series", "StateChange", "FaultChange", "BusLoad", "RunLog",
    "read_bus_log", "decode_messages", "supported_suffixes",
    "drive_state_names", "state_name", "fault_bit_names", "fault_names",
]


# ----------------------------------------------------------------------------- errors
class BusLogError(Exception):
    """Base of the errors of this module; the message says what to do."""


class LogFileNotFound(BusLogError, FileNotFoundError):
    """The log file does not exist."""


class UnsupportedLogFormat(BusLogError, ValueError):
    """python-can has no reader for the file's suffix (the message lists those it has)."""


class NoDriveFrames(BusLogError):
    """The log holds no frame sent by the drive: not a recording of this drive's bus."""


class BadTimestamp(BusLogError, ValueError):
    """A frame's timestamp is not a time (NaN, infinite, or too large to resolve 1 us)."""


# ----------------------------------------------------------------------------- names
def drive_state_names(db: Database | None = None) -> dict[int, str]:
    """Value -> name of the drive state, from the DBC value table of DRIVE_STATUS.drive_state."""
    db = db if db is not None else load_database()
    signal = db.get_message_by_name(STATUS_MESSAGE).get_signal_by_name(STATE_SIGNAL)
    return {int(k): str(v) for k, v in (signal.choices or {}).items()}


def state_name(value: int, names: Mapping[int, str]) -> str:
    """The DBC name of a drive-state value; a value without a name reads STATE_<n>."""
    return names.get(int(value), f"STATE_{int(value)}")


@lru_cache(maxsize=None)
def fault_bit_names(path: Path = FAULTS_PATH) -> dict[int, str]:
    """Bit mask -> name of DRIVE_STATUS.fault_bits, from protocol/faults.toml (the table the
    drive's hdc_drive_fault enum is generated from): {0x0001: "MEAS_LOST", ...}. Empty when the
    table is not there: every bit then reads BIT<n>."""
    try:
        return {f.mask: f.name for f in load_faults(path)}
    except OSError:
        return {}


def fault_names(bits: int, table: Mapping[int, str] | None = None) -> tuple[str, ...]:
    """Names of the set bits of a fault word, lowest bit first; unnamed bits read BIT<n>."""
    table = fault_bit_names() if table is None else table
    return tuple(table.get(1 << b, f"BIT{b}") for b in range(int(bits).bit_length())
                 if int(bits) >> b & 1)


def supported_suffixes() -> tuple[str, ...]:
    """File suffixes python-can's LogReader reads (each also gzip-compressed, as .asc.gz)."""
    from can.io import player
    update = getattr(player, "_update_reader_plugins", None)
    if callable(update):   # reader plugins registered by other packages
        update()
    return tuple(sorted(player.MESSAGE_READERS))


# ----------------------------------------------------------------------------- results
@dataclass(frozen=True)
class Series:
    """One signal: t [s since the first frame of the log] and its values, in bus order."""

    t: np.ndarray
    y: np.ndarray

    def __len__(self) -> int:
        return len(self.t)

    def __iter__(self):  # t, y = series
        return iter((self.t, self.y))


@dataclass(frozen=True)
class StateChange:
    """The drive state became `name` (value `value`) at t, seen first in frame `source`."""

    t: float
    value: int
    name: str
    source: str


@dataclass(frozen=True)
class FaultChange:
    """DRIVE_STATUS.fault_bits became `bits` at t."""

    t: float
    bits: int
    names: tuple[str, ...]


@dataclass(frozen=True)
class BusLoad:
    bits: int            # worst-case bits of the counted frames
    bitrate: int         # bit/s (the DBC's Baudrate)
    duration_s: float

    @property
    def fraction(self) -> float | None:
        """Share of the bus the log's frames used; None for a log shorter than one frame."""
        if self.duration_s <= 0:
            return None
        return self.bits / (self.bitrate * self.duration_s)


@dataclass
class RunLog:
    """A decoded bus log."""

    source: str                                   # file name, or what the caller said
    start_timestamp: float                        # timestamp of the first frame, as recorded
    duration_s: float                             # last frame - first frame (task_run: the run)
    signals: dict[str, dict[str, Series]]         # message -> signal -> accepted values
    frames_total: int
    frames_by_message: dict[str, int]             # every frame with the message's ID
    accepted_by_message: dict[str, int]
    rejected_by_message: dict[str, dict[str, int]]  # message -> E2E status name -> count
    unknown_ids: dict[int, int]                   # IDs not in hdc.dbc -> count
    other_frames: int                             # error, remote, FD or 29-bit ID frames
    state_changes: list[StateChange]
    fault_changes: list[FaultChange]
    state_names: dict[int, str]
    bus_load: BusLoad
    fault_table: dict[int, str] = field(default_factory=dict)
    t_origin: float = 0.0       # times count from this instant, s after the first frame
    # cycle-bound frames (JOINTn_MEAS, FORCE_MEAS, TASK_SETPOINT) refused before the log's
    # first SYNC or TORQUE_CMD: a log that starts mid-run has no cycle to judge them by (the
    # drive ignores them before it knows the cycle too), so they are not counted as rejects
    unjudged_before_cycle: int = 0
    # the joint period of the drive's clock the times are on (SYNC's cycle number x it), or
    # None when they are the recorded timestamps
    joint_period_s: float | None = None
    task_time: bool = False     # t = 0 is where the drive became RUNNING
    # ... or, in a log that starts with the drive RUNNING already, its first frame: the run's
    # true start is not in the log (a `record` begun while a task runs)
    joined_running: bool = False

    @property
    def time_base(self) -> str:
        """What the times of this log count, in words (for a summary or a plot's axis)."""
        if self.joint_period_s is None:
            return "recorded timestamps (wall clock)"
        return f"drive cycles (SYNC) x {self.joint_period_s * 1e3:g} ms"

    @property
    def time_origin(self) -> str:
        """What t = 0 is, in words (for a summary or a plot's axis)."""
        if not self.task_time:
            return "0 = the log's first frame (the drive never ran in it)"
        if self.joined_running:
            return "0 = the log's first frame, the drive RUNNING already"
        return "0 = drive RUNNING"

    @property
    def t_end(self) -> float:
        """The last frame's time on this log's time axis."""
        return self.duration_s - self.t_origin

    def running_since(self) -> float | None:
        """When the drive first became RUNNING (on this log's time axis), or None."""
        for change in self.state_changes:
            if change.name == "RUNNING":
                return change.t
        return None

    def aligned_to_running(self) -> RunLog:
        """The same log with t = 0 where the drive first became RUNNING (task time), so two
        runs overlay sample on sample; unchanged when it never ran. On the drive's clock that
        is the start of the first cycle the drive ran (its measurements are at t = 0)."""
        t0 = self.running_since()
        if t0 is None or self.task_time:    # never ran, or aligned already
            return self
        joined = self.states_seen[:1] == ["RUNNING"]
        if t0 == 0.0:
            return dataclasses.replace(self, task_time=True, joined_running=joined)
        shift = {m: {s: Series(series.t - t0, series.y) for s, series in by.items()}
                 for m, by in self.signals.items()}
        return dataclasses.replace(
            self, signals=shift, t_origin=self.t_origin + t0, task_time=True,
            joined_running=joined,
            state_changes=[dataclasses.replace(c, t=c.t - t0) for c in self.state_changes],
            fault_changes=[dataclasses.replace(c, t=c.t - t0) for c in self.fault_changes])

    def task_run(self, task_period_s: float) -> RunLog:
        """The drive's first RUNNING stretch on task time: t = 0 where it became RUNNING, up
        to the end of the last whole task period it ran (the host's DISARM comes a few cycles
        after the task's last period, and those cycles are no part of the task), every series,
        state and fault change cut to that window, whose length is duration_s and t_end.
        Unchanged when the drive never ran in the log."""
        if not 0 < task_period_s < math.inf:
            raise ValueError(f"task period {task_period_s!r}: must be a finite time > 0 s")
        runs = [i for i, c in enumerate(self.state_changes) if c.name == "RUNNING"]
        if not runs:
            return self
        start = self.state_changes[runs[0]].t
        after = self.state_changes[runs[0] + 1:]
        stop = after[0].t if after else self.t_end
        length = math.floor((stop - start) / task_period_s + 1e-6) * task_period_s
        log = self.aligned_to_running()
        edge = length - 1e-9

        def cut(series: Series, held: bool) -> Series:
            keep = (series.t >= -1e-9) & (series.t < edge)
            if held and not keep[:1].all():   # the set-point in force at t = 0 stays in
                first = int(np.argmax(keep)) if keep.any() else int(np.sum(series.t < 0))
                if first > 0:
                    keep[first - 1] = True
            return Series(series.t[keep], series.y[keep])
        before = [c for c in log.fault_changes if c.t < -1e-9][-1:]
        return dataclasses.replace(
            log, signals={m: {s: cut(x, m in HELD_MESSAGES) for s, x in by.items()}
                          for m, by in log.signals.items()},
            duration_s=length, t_origin=0.0,
            state_changes=[c for c in log.state_changes if -1e-9 <= c.t < edge],
            fault_changes=[dataclasses.replace(c, t=0.0) for c in before]
            + [c for c in log.fault_changes if -1e-9 <= c.t < edge])

    def series(self, message: str, signal: str) -> Series:
        """The accepted values of one signal; empty when no frame of the message came."""
        if message not in self.signals:
            raise KeyError(f"no message {message!r} in hdc.dbc; known: {sorted(self.signals)}")
        by_signal = self.signals[message]
        if signal not in by_signal:
            raise KeyError(f"{message} has no signal {signal!r}; it has {sorted(by_signal)}")
        return by_signal[signal]

    @property
    def rejects_by_status(self) -> dict[str, int]:
        """Rejected frames of all messages per E2E status name (NON_FINITE for NaN/inf)."""
        total: Counter[str] = Counter()
        for per_status in self.rejected_by_message.values():
            total.update(per_status)
        return dict(total)

    @property
    def e2e_rejects(self) -> int:
        return sum(self.rejects_by_status.values())

    @property
    def states_seen(self) -> list[str]:
        """Drive-state names in the order they first appeared."""
        seen: list[str] = []
        for change in self.state_changes:
            if change.name not in seen:
                seen.append(change.name)
        return seen

    @property
    def fault_bits_seen(self) -> int:
        """OR of every fault word the drive reported."""
        bits = 0
        for change in self.fault_changes:
            bits |= change.bits
        return bits

    @property
    def fault_names_seen(self) -> tuple[str, ...]:
        return fault_names(self.fault_bits_seen, self.fault_table)


# ----------------------------------------------------------------------------- reading
def _open_reader(path: Path) -> Iterable[can.Message]:
    suffixes = [s.lower() for s in path.suffixes]
    suffix = suffixes[-2] if len(suffixes) >= 2 and suffixes[-1] == ".gz" else \
        (suffixes[-1] if suffixes else "")
    known = supported_suffixes()
    if suffix not in known:
        raise UnsupportedLogFormat(
            f"{path}: python-can cannot read {''.join(path.suffixes) or 'a file without suffix'}"
            f" logs; supported suffixes: {', '.join(known)} (also gzip-compressed, e.g. "
            ".asc.gz)")
    try:
        return can.LogReader(path)
    except ImportError as exc:   # e.g. .mf4 needs asammdf
        raise UnsupportedLogFormat(f"{path}: the {suffix} reader needs a package that is not "
                                   f"installed: {exc}") from None
    except ValueError as exc:
        raise UnsupportedLogFormat(f"{path}: {exc}; supported suffixes: "
                                   f"{', '.join(known)}") from None
    except Exception as exc:  # a reader that parses a header at open: struct.error, EOFError...
        raise BusLogError(f"{path}: not a readable {suffix} log ({exc})") from exc


def read_bus_log(path: str | Path, *, protocol: Protocol | None = None,
                 require_drive_frames: bool = True, fault_table: Mapping[int, str] | None = None,
                 joint_period_s: float | None = None) -> RunLog:
    """Read and decode a bus log in any format python-can's can.LogReader supports.

    Raises LogFileNotFound, UnsupportedLogFormat, BusLogError (a file the reader cannot parse)
    or NoDriveFrames (no frame sent by the drive; pass require_drive_frames=False to read the
    other nodes' frames of such a log anyway). With joint_period_s the times are on the
    drive's clock (the module docstring)."""
    path = Path(path)
    if not path.is_file():
        raise LogFileNotFound(f"bus log {str(path)!r} not found"
                              + ("" if path.parent.is_dir() else
                                 f" (folder {str(path.parent)!r} does not exist)"))
    reader = _open_reader(path)
    try:
        return decode_messages(reader, protocol=protocol, source=str(path),
                               require_drive_frames=require_drive_frames, fault_table=fault_table,
                               joint_period_s=joint_period_s)
    except BusLogError:
        raise
    except Exception as exc:  # the readers raise anything from ValueError to struct.error
        raise BusLogError(f"{path}: not a readable {path.suffix} log: "
                          f"{type(exc).__name__}: {exc}") from exc
    finally:
        stop = getattr(reader, "stop", None)
        if callable(stop):
            stop()


def on_drive_clock(messages: Iterable[can.Message], joint_period_s: float,
                   protocol: Protocol | None = None) -> list[can.Message]:
    """The frames re-timed on the drive's clock: a frame after SYNC(k-1) and up to SYNC(k)
    is of cycle k (a follower's measurements of k come before SYNC(k), the host's set-points
    for the next task tick after a TORQUE_CMD) and gets the time k x joint_period_s, plus a
    microsecond per frame of its cycle to keep their order. For a bench that runs faster or
    slower than real time (the loopback, a paused world): its recorded wall-clock times say
    how the host's threads were scheduled, not when in the run a frame was, and summaries
    that pair frames by time (the velocity nearest a force sample) would pair across cycles
    on a loaded machine. Frames before the first SYNC are of its cycle (a log that starts in
    mid run has no gap before it); the 60000-cycle wrap is unwound.

    The drive's own frames are timed by the cycle its TORQUE_CMD names (TORQUE_CMD(k) answers
    SYNC(k): cycle k + 1 in the rule above; DRIVE_STATUS and the others it sends after a
    TORQUE_CMD, that one's), not by where they landed among the other nodes' frames: a bus
    that hands a frame to its receivers one after another (python-can's virtual bus) can let
    the cycle master's next SYNC, sent on receiving TORQUE_CMD(k), reach the recorder first."""
    proto = protocol if protocol is not None else Protocol()
    sync_id = proto.message("SYNC").frame_id
    torque_id = proto.message("TORQUE_CMD").frame_id
    drive_ids = {m.frame_id for m in proto.db.messages if DRIVE_NODE in (m.senders or [])}
    messages = list(messages)
    out: list[can.Message] = []
    first = next((n for n in (_sync_number(m, sync_id) for m in messages) if n is not None), 0)
    base, last, cycle, within = 0, -1, first, 0
    answered: int | None = None       # the drive's cycle: SYNC number of its last TORQUE_CMD
    for msg in messages:
        if msg.arbitration_id == sync_id and msg.dlc >= 4 and not msg.is_remote_frame:
            number = msg.data[2] | msg.data[3] << 8
            if number < SYNC_MODULUS:
                if last >= 0 and number < last:
                    base += SYNC_MODULUS
                last = number
                if base + number != cycle:
                    cycle, within = base + number, 0
        own = cycle
        if msg.arbitration_id in drive_ids and not msg.is_remote_frame:
            if msg.arbitration_id == torque_id and msg.dlc >= 4:
                number = msg.data[2] | msg.data[3] << 8
                if number < SYNC_MODULUS:          # nearest to the bus's cycle: the wrap
                    answered = cycle + (number + 1 - cycle + SYNC_MODULUS // 2) \
                        % SYNC_MODULUS - SYNC_MODULUS // 2 - 1
            if answered is not None and abs(answered + 1 - cycle) <= DRIVE_CLOCK_SLIP:
                own = answered + 1
        retimed = copy.copy(msg)
        retimed.timestamp = own * joint_period_s + within * 1e-6
        within += 1
        out.append(retimed)
        if msg.arbitration_id == sync_id and last >= 0:
            cycle, within = base + last + 1, 0
    return out


def _sync_number(msg: can.Message, sync_id: int) -> int | None:
    """The cycle number a SYNC frame carries, None for any other frame."""
    if msg.arbitration_id != sync_id or msg.dlc < 4 or msg.is_remote_frame:
        return None
    number = msg.data[2] | msg.data[3] << 8
    return number if number < SYNC_MODULUS else None


def _check_timestamp(msg: can.Message, number: int, source: str) -> None:
    """BadTimestamp unless frame `number` (1 = the first) has a usable time stamp."""
    stamp = float(msg.timestamp)
    if not abs(stamp) <= MAX_TIMESTAMP_S:      # NaN fails this too
        raise BadTimestamp(
            f"{source}: frame {number} has the timestamp {stamp!r}: a log's timestamps must be "
            f"finite seconds within +-{MAX_TIMESTAMP_S:.0f} (2^32, where a float64 still "
            "resolves 1 us): re-record, or correct the timestamps in the file")


def _is_protocol_frame(msg: can.Message) -> bool:
    return not (msg.is_extended_id or msg.is_remote_frame or msg.is_error_frame or msg.is_fd)


def decode_messages(messages: Iterable[can.Message], *, protocol: Protocol | None = None,
                    source: str = "<messages>", require_drive_frames: bool = True,
                    fault_table: Mapping[int, str] | None = None,
                    joint_period_s: float | None = None) -> RunLog:
    """Decode frames in bus order (what read_bus_log does after opening the file); with
    joint_period_s on the drive's clock when the frames hold a SYNC (module docstring)."""
    proto = protocol if protocol is not None else Protocol()
    clock: float | None = None
    recorded_start = 0.0
    if joint_period_s is not None:
        if not 0 < joint_period_s < math.inf:
            raise ValueError(f"joint period {joint_period_s!r}: must be a finite time > 0 s")
        messages = list(messages)
        for number, msg in enumerate(messages, 1):
            _check_timestamp(msg, number, source)
        sync_id = proto.message("SYNC").frame_id
        if any(_sync_number(m, sync_id) is not None for m in messages):
            recorded_start = float(messages[0].timestamp)
            messages, clock = on_drive_clock(messages, joint_period_s, proto), joint_period_s
    db = proto.db
    names = drive_state_names(db)
    faults = dict(fault_bit_names() if fault_table is None else fault_table)
    drive_messages = {m.name for m in db.messages if DRIVE_NODE in (m.senders or [])}
    try:
        bitrate = int(db.buses[0].baudrate) if db.buses and db.buses[0].baudrate else 0
    except (TypeError, ValueError):
        bitrate = 0
    if bitrate <= 0:
        raise BusLogError("hdc.dbc has no Baudrate attribute: the bus load cannot be estimated")

    times: dict[str, list[float]] = {m.name: [] for m in db.messages}
    values: dict[str, dict[str, list[float]]] = {
        m.name: {s.name: [] for s in m.signals if s.name not in ("crc", "counter")}
        for m in db.messages}
    frames: Counter[str] = Counter()
    accepted: Counter[str] = Counter()
    rejected: dict[str, Counter[str]] = {}
    unknown: Counter[int] = Counter()
    other = 0
    total = 0
    bits = 0
    t0: float | None = None
    t_last = 0.0
    state_changes: list[StateChange] = []
    fault_changes: list[FaultChange] = []
    cycle_bound = {m.name for m in db.messages if e2e_config(m).cycle_bound}
    cycle_known = False
    unjudged = 0

    for msg in messages:
        total += 1
        _check_timestamp(msg, total, source)
        if t0 is None:
            t0 = float(msg.timestamp)
        t = float(msg.timestamp) - t0
        t_last = max(t_last, t)
        if not msg.is_error_frame and not msg.is_fd:
            bits += worst_case_bits(0 if msg.is_remote_frame else min(int(msg.dlc), 8))
        if not _is_protocol_frame(msg):
            other += 1
            continue
        try:
            name = db.get_message_by_frame_id(msg.arbitration_id).name
        except KeyError:
            unknown[msg.arbitration_id] += 1
            continue
        frames[name] += 1
        try:
            rx = proto.decode(msg)
        except FrameRejected as exc:
            if name in cycle_bound and not cycle_known:
                unjudged += 1   # judged at cycle 0: right for a log from the first cycle on
                continue
            key = exc.status.name if exc.status is not None else NON_FINITE
            rejected.setdefault(name, Counter())[key] += 1
            continue
        except ProtocolError:
            unknown[msg.arbitration_id] += 1
            continue
        accepted[name] += 1
        if name in CLOCK_STEPS:
            cycle_known = True
        times[name].append(t)
        if clock is not None:       # a drive frame answers SYNC(k): it reports cycle k
            t = max(0.0, (math.floor(t / clock + 1e-6) - 1) * clock)
        for key, value in rx.signals.items():
            values[name][key].append(float(value))
        if name in STATE_SOURCES and STATE_SIGNAL in rx.signals:
            value = int(rx.signals[STATE_SIGNAL])
            if not state_changes or state_changes[-1].value != value:
                state_changes.append(StateChange(t, value, state_name(value, names), name))
        if name == STATUS_MESSAGE and "fault_bits" in rx.signals:
            word = int(rx.signals["fault_bits"])
            if not fault_changes or fault_changes[-1].bits != word:
                fault_changes.append(FaultChange(t, word, fault_names(word, faults)))

    if require_drive_frames and not any(frames[m] for m in drive_messages):
        ids = ", ".join(f"0x{i:03X}" for i, _ in unknown.most_common(5))
        raise NoDriveFrames(
            f"{source}: no frame sent by the drive ({', '.join(sorted(drive_messages))}) among "
            f"{total} frames ({sum(frames.values())} of hdc.dbc"
            + (f"; most frequent unknown IDs {ids}" if ids else "")
            + "): is this a recording of the drive's bus, with the drive running?")

    signals = {
        m: {s: Series(np.asarray(times[m], dtype=float), np.asarray(v, dtype=float))
            for s, v in per_signal.items()}
        for m, per_signal in values.items()}
    return RunLog(
        source=source, duration_s=t_last,
        start_timestamp=recorded_start if clock is not None else t0 if t0 is not None else 0.0,
        signals=signals, frames_total=total, frames_by_message=dict(frames),
        accepted_by_message=dict(accepted),
        rejected_by_message={m: dict(c) for m, c in rejected.items()},
        unknown_ids=dict(unknown), other_frames=other, state_changes=state_changes,
        fault_changes=fault_changes, state_names=names,
        bus_load=BusLoad(bits=bits, bitrate=bitrate, duration_s=t_last), fault_table=faults,
        unjudged_before_cycle=unjudged, joint_period_s=clock)
