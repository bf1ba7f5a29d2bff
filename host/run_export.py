"""A decoded run exported for other tools: its signals by the names and units of
protocol/signals.toml, on the drive's clock (t = 0 where the drive became RUNNING).

    write_export(log, Path("run.csv"))    # one table, units in the header: PlotJuggler
    write_export(log, Path("run.mf4"))    # ASAM MDF4 of decoded signals: the asammdf GUI
    write_export(log, Path("run.mcap"))   # a JSON topic per message: Foxglove, PlotJuggler

`log` is a host.bus_log.RunLog on the drive's clock, cut to its run (RunLog.task_run, what the
console's `plotlog` reads). Exported are the signals the table names a wire signal for
(protocol fields such as crc and counter are not), plus the task-frame quantities
host.run_summary derives (force_normal and velocity_tangential with a surface, else
force_magnitude and tip_speed). A name carried by two frames (drive_state, cycle) is taken
from the first of them in the DBC.

Time base: each sample at the start of the joint cycle it belongs to (host.bus_log.on_drive_clock:
SYNC's cycle number x the joint period, whatever the machine's speed): a measurement in its
own cycle, a frame the drive sends (TORQUE_CMD, DRIVE_STATUS) in the cycle whose SYNC it
answers, a set-point in the cycle it was sent in. The set-point in force when the run started
is exported at t = 0.

MF4 and MCAP keep each group at its own instants (a message, or a derived quantity at its
source's instants): nothing is resampled. The CSV is one row per joint cycle of the run: a
signal sampled at the task rate holds its latest sample until the next (zero-order hold, as
the drive holds them), so every cell has a number.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hil.plant.surface import Surface
from protocol import signals

from .bus_log import DRIVE_NODE, HELD_MESSAGES, RunLog
from .run_summary import Arm, task_signals

__all__ = ["ExportRefused", "Channel", "Group", "EXPORT_SUFFIXES", "export_groups",
           "write_export", "write_csv", "write_mf4", "write_mcap", "MCAP_TOPIC_PREFIX"]

EXPORT_SUFFIXES = (".csv", ".mf4", ".mcap")
MCAP_TOPIC_PREFIX = "/hdc/"
SAME_INSTANT_S = 1e-6   # on_drive_clock spaces the frames of one cycle a microsecond apart


class ExportRefused(ValueError):
    """The run cannot be exported as asked; the message says what to do."""


@dataclass(frozen=True)
class Channel:
    name: str             # protocol/signals.toml
    unit: str
    description: str
    y: np.ndarray


@dataclass(frozen=True)
class Group:
    """Channels sampled at the same instants: one message, or a derived quantity's source."""

    name: str             # the DBC message, or "task_frame_force" / "task_frame_velocity"
    t: np.ndarray         # s on the drive's clock, 0 = RUNNING
    channels: tuple[Channel, ...]


def _channel(name: str, y: np.ndarray) -> Channel:
    s = signals.signal(name)
    return Channel(s.name, s.unit, s.description, np.asarray(y, dtype=float))


def _cycle_times(t: np.ndarray, joint_period_s: float, answers: bool) -> np.ndarray:
    """Frame times -> the start of their joint cycle (module doc)."""
    k = np.floor(t / joint_period_s + SAME_INSTANT_S / joint_period_s / 2)
    return (k - (1 if answers else 0)) * joint_period_s


def export_groups(log: RunLog, *, surface: Surface | None = None, arm: Arm = Arm()
                  ) -> list[Group]:
    """The run's exported signals, grouped by their instants (module doc)."""
    if log.joint_period_s is None or not log.task_time:
        raise ExportRefused(
            f"{log.source}: the log is not on the drive's clock from its run (no SYNC, or the "
            "drive never became RUNNING in it): an export needs both; record a run (`run "
            "--record LOG`, or `record LOG` while a task runs)")
    from protocol.codec import load_database
    db = load_database()
    tj = log.joint_period_s
    groups: list[Group] = []
    taken: set[str] = set()
    for message in db.messages:
        by_signal = log.signals.get(message.name, {})
        named = [(signals.for_wire(message.name, s), series) for s, series in by_signal.items()]
        named = [(sig, series) for sig, series in named
                 if sig is not None and sig.name not in taken and len(series)]
        if not named:
            continue
        t = _cycle_times(named[0][1].t, tj, DRIVE_NODE in (message.senders or []))
        keep = t >= -SAME_INSTANT_S
        if message.name in HELD_MESSAGES:         # the set-point in force at t = 0
            t = np.maximum(t, 0.0)
            keep = np.ones(len(t), dtype=bool)
            keep[:-1] &= t[1:] > t[:-1]          # one value per instant: the latest
        channels = tuple(_channel(sig.name, series.y[keep]) for sig, series in named)
        taken.update(c.name for c in channels)
        groups.append(Group(message.name, np.round(t[keep] / tj) * tj, channels))

    sig = task_signals(log, surface=surface, arm=arm)
    force = [(sig.force_label, sig.force)]
    velocity = [(sig.velocity_label, sig.velocity)]
    if sig.has_surface:
        force.append(("force_tangential", sig.f_tangential))
        velocity.append(("velocity_normal", sig.v_normal))
    for name, t, pairs in (("task_frame_force", sig.force_t, force),
                           ("task_frame_velocity", sig.joint_t, velocity)):
        if len(t):
            groups.append(Group(name, np.round(_cycle_times(t, tj, False) / tj) * tj,
                                tuple(_channel(n, y) for n, y in pairs)))
    if not groups:
        raise ExportRefused(f"{log.source}: no signal of the run to export")
    return groups


# ----------------------------------------------------------------------------- writers
def write_csv(groups: list[Group], path: Path, duration_s: float, joint_period_s: float
              ) -> int:
    """One row per joint cycle from 0 to the run's end, held values (module doc); the
    header is `t [s]` and each signal's `name [unit]`. Returns the number of rows."""
    n = max(1, round(duration_s / joint_period_s))
    t = np.arange(n) * joint_period_s
    columns = [t]
    header = [signals.column("t")]
    for g in groups:
        i = np.searchsorted(g.t, t + SAME_INSTANT_S / 2, side="right") - 1
        for c in g.channels:
            col = c.y[np.clip(i, 0, None)] if len(c.y) else np.full(n, np.nan)
            col = np.where(i >= 0, col, np.nan)
            columns.append(col)
            header.append(signals.column(c.name))
    table = np.column_stack(columns) + 0.0         # + 0.0: no "-0" cells
    np.savetxt(path, table, delimiter=",", header=",".join(header), comments="", fmt="%.9g")
    return n


def write_mf4(groups: list[Group], path: Path, log: RunLog) -> int:
    """ASAM MDF 4.10, one channel group per Group (its comment the group's name), every
    channel with its unit and description. Returns the number of channels."""
    from datetime import datetime, timezone

    from asammdf import MDF, Signal
    mdf = MDF(version="4.10")
    if math.isfinite(log.start_timestamp) and log.start_timestamp > 0:
        mdf.header.start_time = datetime.fromtimestamp(log.start_timestamp, timezone.utc)
    mdf.header.comment = (f"{Path(log.source).name}: decoded by hdcon export; time: "
                          f"{log.time_base}, {log.time_origin}")
    count = 0
    for g in groups:
        mdf.append([Signal(samples=c.y, timestamps=g.t, name=c.name, unit=c.unit,
                           comment=c.description) for c in g.channels], comment=g.name)
        count += len(g.channels)
    mdf.save(path, overwrite=True)
    mdf.close()
    return count


def write_mcap(groups: list[Group], path: Path, log: RunLog) -> int:
    """MCAP with a JSON-encoded topic per Group (/hdc/<group>), a JSON schema per topic whose
    properties carry each signal's unit and description, log and publish time = the drive's
    clock in ns from 0 = RUNNING. Returns the number of messages."""
    from mcap.writer import CompressionType, Writer
    messages: list[tuple[int, int, bytes]] = []        # (time ns, channel, data)
    with open(path, "wb") as f:
        writer = Writer(f, compression=CompressionType.ZSTD)
        writer.start(profile="", library="hdcon export (hybrid drive)")
        for g in groups:
            schema = {"title": g.name, "type": "object", "properties": {
                c.name: {"type": "number", "unit": c.unit,
                         "description": f"{c.description} [{c.unit or '-'}]"}
                for c in g.channels}}
            schema_id = writer.register_schema(name=g.name, encoding="jsonschema",
                                               data=json.dumps(schema).encode())
            channel = writer.register_channel(
                topic=MCAP_TOPIC_PREFIX + g.name, message_encoding="json", schema_id=schema_id,
                metadata={c.name: c.unit for c in g.channels})
            for i, t in enumerate(g.t):
                row = {c.name: _json_number(c.y[i]) for c in g.channels}
                messages.append((round(t * 1e9), channel, json.dumps(row).encode()))
        messages.sort(key=lambda m: m[0])               # time order, as players read it
        for seq, (ns, channel, data) in enumerate(messages):
            writer.add_message(channel_id=channel, log_time=ns, publish_time=ns, data=data,
                               sequence=seq)
        writer.add_metadata("hdc_run", {
            "source": str(log.source), "time_base": f"{log.time_base}, {log.time_origin}",
            "duration_s": f"{log.duration_s:g}",
            "recorded_start_unix_s": f"{log.start_timestamp:.6f}"})
        writer.finish()
    return len(messages)


def _json_number(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None      # JSON has no NaN


def write_export(log: RunLog, path: Path, *, surface: Surface | None = None,
                 arm: Arm = Arm()) -> str:
    """Write the run to path (.csv, .mf4 or .mcap); returns what was written, in words.
    ExportRefused for another suffix, a missing folder or a log that is not a run."""
    suffix = path.suffix.lower()
    if suffix not in EXPORT_SUFFIXES:
        raise ExportRefused(f"{path}: export writes {', '.join(EXPORT_SUFFIXES)} (a bus log "
                            "in another format: `record` it)")
    if not path.parent.is_dir():
        raise ExportRefused(f"{path}: the folder {str(path.parent)!r} does not exist: create "
                            f"it (mkdir -p {path.parent}) or export somewhere else")
    groups = export_groups(log, surface=surface, arm=arm)
    channels = sum(len(g.channels) for g in groups)
    assert log.joint_period_s is not None
    if suffix == ".csv":
        rows = write_csv(groups, path, log.duration_s, log.joint_period_s)
        return f"{channels} signals x {rows} joint cycles (task-rate signals held)"
    if suffix == ".mf4":
        write_mf4(groups, path, log)
        return f"{channels} signals in {len(groups)} channel groups (MDF 4.10)"
    count = write_mcap(groups, path, log)
    return f"{channels} signals on {len(groups)} JSON topics, {count} messages (MCAP)"
