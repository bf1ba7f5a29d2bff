"""What a Linux process needs to keep a 1 kHz cycle, with what the kernel lets this user have:
the SCHED_FIFO scheduler, memory locked in RAM (mlockall), one CPU (affinity), no garbage
collection in the loop (gc.freeze after set-up, then gc.disable), and sleeps to absolute
deadlines on CLOCK_MONOTONIC (clock_nanosleep with TIMER_ABSTIME), so that a late wake-up
never shifts the grid. Each grant is reported, with the reason when it was refused.

Shared by the two real-time processes of the bench: the follower (hil.bench.follower) and the
drive on its own timer (hil.bench.drive_timer)."""
from __future__ import annotations

import ctypes
import ctypes.util
import errno
import gc
import os
import time
from dataclasses import asdict, dataclass, field

import can
import numpy as np

MCL_CURRENT = 1
MCL_FUTURE = 2
TIMER_ABSTIME = 1

_libc = ctypes.CDLL(ctypes.util.find_library("c") or None, use_errno=True)


class _Timespec(ctypes.Structure):
    _fields_ = [("tv_sec", ctypes.c_long), ("tv_nsec", ctypes.c_long)]


_libc.clock_nanosleep.argtypes = [ctypes.c_int, ctypes.c_int, ctypes.POINTER(_Timespec),
                                  ctypes.c_void_p]
_libc.clock_nanosleep.restype = ctypes.c_int
_libc.mlockall.argtypes = [ctypes.c_int]
_libc.mlockall.restype = ctypes.c_int


@dataclass
class RealtimeGrant:
    """What the process got; a refusal names its reason and what would grant it."""

    scheduler: str = "SCHED_OTHER (not asked)"
    memory: str = "not locked (not asked)"
    cpus: list[int] = field(default_factory=list)
    gc: str = "enabled"

    def as_dict(self) -> dict[str, object]:
        return asdict(self)

    def line(self) -> str:
        return (f"scheduler {self.scheduler}; memory {self.memory}; CPUs {self.cpus}; "
                f"garbage collector {self.gc}")


def enter_realtime(*, priority: int | None, cpu: int | None,
                   lock_memory: bool = True) -> RealtimeGrant:
    """Ask for SCHED_FIFO at `priority` (None: stay SCHED_OTHER), pin to `cpu` (None: keep the
    affinity), lock memory. Never raises for a refusal: a bench on a laptop without the
    rights still runs, and says what it did not get."""
    grant = RealtimeGrant()
    if priority is not None:
        try:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
            grant.scheduler = f"SCHED_FIFO priority {priority}"
        except (OSError, ValueError) as e:   # EPERM: no CAP_SYS_NICE and RLIMIT_RTPRIO 0
            grant.scheduler = (f"SCHED_OTHER (SCHED_FIFO refused: {e}; grant CAP_SYS_NICE or "
                               "raise RLIMIT_RTPRIO, e.g. `ulimit -r 99` in limits.conf)")
    if cpu is not None:
        try:
            os.sched_setaffinity(0, {cpu})
        except OSError as e:
            grant.scheduler += f"; affinity to CPU {cpu} refused: {e}"
    grant.cpus = sorted(os.sched_getaffinity(0))
    if lock_memory:
        if _libc.mlockall(MCL_CURRENT | MCL_FUTURE) == 0:
            grant.memory = "locked (mlockall MCL_CURRENT|MCL_FUTURE)"
        else:
            err = ctypes.get_errno()
            grant.memory = (f"not locked (mlockall refused: {os.strerror(err)}; raise "
                            "RLIMIT_MEMLOCK, `ulimit -l unlimited`, or grant CAP_IPC_LOCK)")
    return grant


def freeze_heap(grant: RealtimeGrant) -> None:
    """After set-up: everything allocated so far moves to the permanent generation (never
    scanned) and the collector is off, so no collection pause can land in a cycle. The loop
    must not build reference cycles: refcounting frees what it allocates."""
    gc.collect()
    gc.freeze()
    gc.disable()
    grant.gc = "frozen after set-up, disabled in the loop"


def tracked_objects() -> int:
    """Objects the collector tracks: their growth over a loop is what it leaked."""
    return len(gc.get_objects())


class AbsoluteSleep:
    """clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME): wake at an instant of
    time.monotonic_ns(), whatever happened since the deadline was computed. One timespec,
    reused: the call allocates nothing that lives."""

    def __init__(self) -> None:
        self._ts = _Timespec()
        self._ref = ctypes.byref(self._ts)

    def until(self, t_ns: int) -> None:
        self._ts.tv_sec, self._ts.tv_nsec = divmod(t_ns, 1_000_000_000)
        while _libc.clock_nanosleep(time.CLOCK_MONOTONIC, TIMER_ABSTIME, self._ref, None) \
                == errno.EINTR:
            pass


class LatencyRecord:
    """A fixed number of samples (ns) in a preallocated array: the loop appends nothing that
    grows. Samples past the capacity are counted, not kept."""

    def __init__(self, capacity: int) -> None:
        self.samples = np.zeros(max(capacity, 1), dtype=np.int64)
        self.samples.fill(0)   # touch every page now: no page fault in the loop
        self.count = 0
        self.dropped = 0

    def add(self, ns: int) -> None:
        if self.count < self.samples.size:
            self.samples[self.count] = ns
            self.count += 1
        else:
            self.dropped += 1

    def figures_us(self) -> dict[str, float | int | None]:
        s = self.samples[:self.count] / 1e3
        if s.size == 0:
            return {"n": 0, "p50": None, "p99": None, "max": None}
        return {"n": int(s.size), "p50": round(float(np.percentile(s, 50)), 1),
                "p99": round(float(np.percentile(s, 99)), 1), "max": round(float(s.max()), 1)}


def open_bus(interface: str, channel: str, port: int | None = None) -> can.BusABC:
    """A python-can bus; `port` is udp_multicast's UDP port (one per bench on a machine, so
    that two benches never share a bus)."""
    kwargs: dict[str, object] = {}
    if interface == "udp_multicast":
        kwargs["fd"] = False   # classic CAN, as hdc.dbc
        if port is not None:
            kwargs["port"] = port
    elif port is not None:
        raise ValueError(f"--port is for udp_multicast, not {interface}")
    try:
        return can.Bus(interface=interface, channel=channel, **kwargs)
    except (can.CanError, OSError, ValueError) as e:
        raise SystemExit(f"cannot open python-can {interface} {channel}: {e}") from None
