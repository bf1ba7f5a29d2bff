"""The drive's trace buffer (firmware/drive/trace.c) driven through cffi, one joint tick at a time."""
from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import pytest

import drivecore

N_SIGNALS = 8


@dataclass
class Trace:
    """A trace buffer plus a joint-tick counter; signal vectors come from a function of the tick."""

    ffi: Any
    lib: Any
    tr: Any
    tick: int = 0

    def configure(self, signals: Sequence[int], decimation: int = 1, channels: int | None = None) -> int:
        sig = self.ffi.new("uint8_t[4]", list(signals) + [0] * (4 - len(signals)))
        n = len(signals) if channels is None else channels
        return int(self.lib.hdc_trace_configure(self.tr, n, sig, decimation))

    def arm(self, mode: int, source: int = 0, level: float = 0.0, pretrigger: int = 0) -> int:
        return int(self.lib.hdc_trace_arm(self.tr, mode, source, level, pretrigger))

    def sample(self, values: Sequence[float], fault: bool = False, n_signals: int | None = None) -> None:
        vec = self.ffi.new("float[]", [float(v) for v in values] or [0.0])
        n = len(values) if n_signals is None else n_signals
        self.lib.hdc_trace_sample(self.tr, vec, n, fault)
        self.tick += 1

    def run(self, fn: Callable[[int], Sequence[float]], ticks: int,
            fault: Callable[[int], bool] = lambda k: False) -> None:
        for _ in range(ticks):
            self.sample(fn(self.tick), fault(self.tick))

    def run_until_done(self, fn: Callable[[int], Sequence[float]], max_ticks: int = 200_000,
                       fault: Callable[[int], bool] = lambda k: False) -> None:
        for _ in range(max_ticks):
            if self.state == self.lib.HDC_TRACE_DONE:
                return
            self.sample(fn(self.tick), fault(self.tick))
        raise AssertionError(f"capture not done after {max_ticks} ticks (state {self.state})")

    @property
    def state(self) -> int:
        return int(self.tr.state)

    def read(self, index: int) -> tuple[int, float]:
        out = self.ffi.new("float *", -12345.0)
        rc = int(self.lib.hdc_trace_read(self.tr, index, out))
        return rc, float(out[0])

    def values(self) -> list[float]:
        n = int(self.lib.hdc_trace_readable(self.tr))
        vals = []
        for i in range(n):
            rc, v = self.read(i)
            assert rc == self.lib.HDC_TRACE_OK, (i, rc)
            vals.append(v)
        return vals

    def channel(self, c: int) -> list[float]:
        return self.values()[c::int(self.tr.channels)]

    def settings(self) -> tuple[Any, ...]:
        t = self.tr
        return (int(t.channels), tuple(t.signal), int(t.decimation), int(t.mode), int(t.source),
                float(t.level), int(t.pretrigger), int(t.state), int(t.length), int(t.head),
                int(t.recorded), int(t.post_left), int(t.trigger_sample), int(t.decim_count))


def ramp(k: int) -> list[float]:
    """Signal 0 is the tick itself (so a value names its tick), 1..7 are offsets of it."""
    return [float(k)] + [1000.0 * i + k for i in range(1, N_SIGNALS)]


@pytest.fixture
def trace() -> Trace:
    fw = drivecore.load("f32")
    tr = fw.ffi.new("hdc_trace *")
    fw.lib.hdc_trace_init(tr)
    return Trace(ffi=fw.ffi, lib=fw.lib, tr=tr)
