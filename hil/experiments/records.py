"""Writing a run to disk: the complete signal record (NPZ, and CSV for spreadsheets) and the
bus log in candump's log format, written and read by python-can."""
from __future__ import annotations

from pathlib import Path

import can
import numpy as np

from hil.bench.lockstep import RunRecord

CHANNEL = "vcan0"


def save_signals(rec: RunRecord, npz: Path, csv: Path) -> None:
    arrays = rec.arrays()
    np.savez(npz, joint_period=rec.joint_period, task_period=rec.task_period, **arrays)
    cols: list[tuple[str, np.ndarray]] = []
    for name, a in arrays.items():
        if a.ndim == 1:
            cols.append((name, a))
        else:
            cols.extend((f"{name}_{j + 1}", a[:, j]) for j in range(a.shape[1]))
    header = ",".join(n for n, _ in cols)
    np.savetxt(csv, np.column_stack([c.astype(float) for _, c in cols]), delimiter=",",
               header=header, comments="", fmt="%.9g")


def save_bus_log(rec: RunRecord, path: Path) -> None:
    """candump -l format, simulated timestamps; `can.LogReader(path)` reads it back."""
    with can.CanutilsLogWriter(path, channel=CHANNEL) as writer:
        for f in rec.frames:
            m = can.Message(timestamp=f.timestamp, arbitration_id=f.msg.arbitration_id,
                            is_extended_id=False, dlc=f.msg.dlc, data=bytes(f.msg.data),
                            channel=CHANNEL, is_rx=f.direction == "rx")
            writer.on_message_received(m)
