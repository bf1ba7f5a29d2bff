"""One CAN frame as the drive's port hands it over (hdc_can_frame), and the drive's states."""
from __future__ import annotations

from typing import NamedTuple

from protocol.dbc import DriveState


class Frame(NamedTuple):
    """id, dlc (0..15: a port may pass a bad one) and the 8 data bytes (zero-padded)."""

    id: int
    dlc: int
    data: bytes


# hdc_drive_state (firmware/drive/drive.h), the DBC's drive_state values
State = DriveState


# How far a state is from commanding torque: a drive may only ever be as cautious as its twin
# or more (a rejected frame may make the E2E supervision fault it, never let it do more).
CAUTION = {State.RUNNING: 0, State.ARMED: 1, State.IDLE: 2, State.BOOT: 3, State.FAULT: 4,
           State.ESTOP: 5}


def padded(payload: bytes) -> bytes:
    return payload[:8].ljust(8, b"\0")
