"""The drive firmware (firmware/drive, through drivecore's cffi library) as the random-frame run
sees it: frames in, frames out, a few state variables, and its memory compared with a twin's.

The twin method needs "did this frame change anything that matters": the whole hdc_drive
struct is compared field by field (padding left out: struct copies carry stack garbage in it),
except the E2E bookkeeping that a rejected frame is meant to change (the error and status
counters, the state machines' windows, the answer counters and the TX ring). What a state
machine's window does later is judged by the outputs and the states (safety_monitor)."""
from __future__ import annotations

import bisect
import re
from dataclasses import dataclass
from functools import lru_cache
from typing import Any, Protocol

import numpy as np

import drivecore

from .frame import Frame


class DriveUnderTest(Protocol):
    """What the random-frame run needs of a drive: the firmware, or a fake one with a planted
    bug (tests/properties/test_monitor_catches.py)."""

    @property
    def state(self) -> int: ...

    @property
    def fault_bits(self) -> int: ...

    @property
    def joint_ratio(self) -> int: ...

    @property
    def force_axes(self) -> int: ...

    @property
    def trace_granted(self) -> bool: ...

    @property
    def start_pending(self) -> bool: ...

    def tau_max(self) -> tuple[float, float]: ...

    def power_on(self) -> None: ...

    def boot(self) -> None: ...

    def receive(self, frame: Frame) -> list[Frame]: ...

    def sync_timeout(self) -> list[Frame]: ...

    def copy_from(self, other: Any) -> None: ...

    def effect_differences(self, other: Any) -> list[str]: ...


# E2E bookkeeping a rejected frame may change (see the module docstring). rx[i]: the counters
# and the last status; the receiver's reference (synced, last_counter, last_request) is not here:
# a rejected frame that moves it changes what the drive accepts next. sync_candidate is: once
# the cycle master is lost, every SYNC refused is remembered as where a new count would start
# if the next SYNC continued it; the next genuine SYNC replaces it, so a lone replay leaves
# what the drive does next as it was (the outputs and states after it are still compared).
_BOOKKEEPING = re.compile(
    r"^(rx\[\d+\]\.(last_status|error_count|lost_count|status_count)"
    r"|sm\[\d+\]\..*"
    r"|e2e_errors|value_rejects|sync_candidate|sync_candidate_valid"
    r"|tx_param\..*|tx_trace_status\..*|param_request|param_op"
    r"|txq\[\d+\]\..*|tx_head)$")


@dataclass(frozen=True)
class _Layout:
    """Byte mask of the fields that carry effects, and the leaf fields by offset (to name a
    difference)."""

    effect: np.ndarray        # bool per byte of hdc_drive
    starts: list[int]
    leaves: list[tuple[int, int, str]]

    def name(self, offset: int) -> str:
        i = bisect.bisect_right(self.starts, offset) - 1
        start, end, path = self.leaves[i]
        return path if start <= offset < end else f"byte {offset}"


def _walk(ffi: Any, ctype: Any, offset: int, path: str, out: list[tuple[int, int, str]]) -> None:
    kind = ctype.kind
    if kind == "struct":
        for name, field in ctype.fields:
            _walk(ffi, field.type, offset + field.offset, f"{path}.{name}" if path else name, out)
    elif kind == "array" and ctype.item.kind == "struct":
        size = ffi.sizeof(ctype.item)
        for i in range(ctype.length):
            _walk(ffi, ctype.item, offset + i * size, f"{path}[{i}]", out)
    else:   # a number, an enum, a pointer, or an array of them: one run of bytes
        out.append((offset, offset + ffi.sizeof(ctype), path))


@lru_cache(maxsize=None)
def _layout(ffi: Any, counter_free: tuple[int, ...]) -> _Layout:
    """`counter_free`: receive streams whose E2E counter decides nothing (TRACE_CONFIG and
    TRACE_TRIGGER: the grant is their freshness, drive.c take_trace_grant), all bookkeeping."""
    leaves: list[tuple[int, int, str]] = []
    _walk(ffi, ffi.typeof("hdc_drive"), 0, "", leaves)
    leaves.sort()
    effect = np.zeros(ffi.sizeof("hdc_drive"), dtype=bool)
    free = tuple(f"rx[{i}]." for i in counter_free)
    for start, end, path in leaves:
        if not _BOOKKEEPING.match(path) and not path.startswith(free):
            effect[start:end] = True
    return _Layout(effect=effect, starts=[s for s, _, _ in leaves], leaves=leaves)


class FirmwareDrive:
    """One hdc_drive in process memory, booted without a parameter store (SAVE is refused, so
    a twin that copies it shares no flash)."""

    def __init__(self, fw: drivecore.Firmware, cfg: Any, limits: Any = None) -> None:
        self.fw = fw
        ffi, lib = fw.ffi, fw.lib
        self._ffi, self._lib = ffi, lib
        self._cfg = cfg
        if limits is None:
            limits = ffi.new("hdc_drive_limits *")
            lib.hdc_drive_default_limits(cfg, limits)
        self._limits = limits
        self.drive = ffi.new("hdc_drive *")
        self._size = ffi.sizeof("hdc_drive")
        self._rx = ffi.new("hdc_can_frame *")
        self._tx = ffi.new("hdc_can_frame *")
        self._bytes = np.frombuffer(ffi.buffer(self.drive), dtype=np.uint8)  # a live view
        self._layout = _layout(ffi, (int(lib.HDC_RX_TRACE_CONFIG), int(lib.HDC_RX_TRACE_TRIGGER)))
        self.power_on()
        self.boot()

    # -- state the run reads ------------------------------------------------------------------
    @property
    def state(self) -> int:
        return int(self.drive.state)

    @property
    def fault_bits(self) -> int:
        return int(self.drive.fault_bits)

    @property
    def joint_ratio(self) -> int:
        return int(self.drive.cfg.joint_ratio)

    @property
    def force_axes(self) -> int:
        return int(self.drive.cfg.force_axes)

    @property
    def trace_granted(self) -> bool:
        return bool(self.drive.trace_granted)

    @property
    def start_pending(self) -> bool:
        """A START accepted and waiting for its task cycle."""
        return bool(self.drive.start_requested)

    def tau_max(self) -> tuple[float, float]:
        t = self.drive.cfg.sliding.tau_max
        return float(t[0]), float(t[1])

    # -- inputs -------------------------------------------------------------------------------
    def power_on(self) -> None:
        st = self._lib.hdc_drive_init(self.drive, self._cfg, self._limits)
        if st != self._lib.HDC_OK:
            raise ValueError("hdc_drive_init refused the configuration: "
                             + self._ffi.string(self._lib.hdc_status_name(st)).decode())

    def boot(self) -> None:
        self._lib.hdc_drive_boot(self.drive, self._ffi.NULL)

    def receive(self, frame: Frame) -> list[Frame]:
        rx = self._rx
        rx.id = frame.id
        rx.dlc = frame.dlc
        self._ffi.memmove(rx.data, frame.data, 8)
        self._lib.hdc_drive_receive(self.drive, rx)
        return self._drain()

    def sync_timeout(self) -> list[Frame]:
        self._lib.hdc_drive_sync_timeout(self.drive)
        return self._drain()

    def _drain(self) -> list[Frame]:
        out = []
        tx, lib, drive, buffer = self._tx, self._lib, self.drive, self._ffi.buffer
        while lib.hdc_drive_pop_tx(drive, tx):
            out.append(Frame(tx.id, tx.dlc, buffer(tx.data, 8)[:]))
        return out

    # -- the twin -----------------------------------------------------------------------------
    def copy_from(self, other: FirmwareDrive) -> None:
        self._ffi.memmove(self.drive, other.drive, self._size)

    def effect_differences(self, other: FirmwareDrive) -> list[str]:
        """The fields (but E2E bookkeeping) in which this drive differs from `other`."""
        layout = self._layout
        diff = np.flatnonzero((self._bytes != other._bytes) & layout.effect)
        if diff.size == 0:
            return []
        names: dict[str, None] = {}
        for offset in diff[:64]:
            names[layout.name(int(offset))] = None
        return list(names)
