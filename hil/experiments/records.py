"""Writing a run to disk: the complete signal record (NPZ, and CSV for spreadsheets, its
columns named as protocol/signals.toml names them) and the bus log in candump's log format,
written and read by python-can."""
from __future__ import annotations

from pathlib import Path

import can
import numpy as np

from hil.bench.lockstep import RunRecord
from protocol import signals

CHANNEL = "vcan0"


def record_columns(rec: RunRecord) -> list[str]:
    """The CSV header: each array (each column of a 2-D one) by its name and unit in
    protocol/signals.toml, e.g. `q2 [rad]`, `force_normal [N]` (UnknownSignal for an array the
    table does not name: add it there)."""
    out: list[str] = []
    for name, a in rec.arrays().items():
        idx = [None] if a.ndim == 1 else list(range(a.shape[1]))
        out.extend(signals.for_record(name, j).column for j in idx)
    return out


def save_signals(rec: RunRecord, npz: Path, csv: Path) -> None:
    arrays = rec.arrays()
    np.savez(npz, joint_period=rec.joint_period, task_period=rec.task_period, **arrays)
    header = ",".join(record_columns(rec))
    cols: list[np.ndarray] = []
    for a in arrays.values():
        cols.extend([a] if a.ndim == 1 else [a[:, j] for j in range(a.shape[1])])
    np.savetxt(csv, np.column_stack([c.astype(float) for c in cols]), delimiter=",",
               header=header, comments="", fmt="%.9g")


def save_bus_log(rec: RunRecord, path: Path) -> None:
    """candump -l format, simulated timestamps; `can.LogReader(path)` reads it back."""
    with can.CanutilsLogWriter(path, channel=CHANNEL) as writer:
        for f in rec.frames:
            m = can.Message(timestamp=f.timestamp, arbitration_id=f.msg.arbitration_id,
                            is_extended_id=False, dlc=f.msg.dlc, data=bytes(f.msg.data),
                            channel=CHANNEL, is_rx=f.direction == "rx")
            writer.on_message_received(m)
