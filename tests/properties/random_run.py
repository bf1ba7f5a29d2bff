"""A random-frame run: Traffic's events into a drive and its twin, SafetyMonitor after every
frame. A failure names the seed and the frame, and shows the frames before it."""
from __future__ import annotations

import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass

from .firmware_drive import DriveUnderTest
from .frame import State
from .safety_monitor import PropertyViolation, SafetyMonitor, Tally
from .traffic import BOOT, PERIOD_END, POWER_ON, Delivery, Rates, Traffic

SEED_VARIABLE = "HDC_PROPERTY_SEED"
FRAMES_VARIABLE = "HDC_PROPERTY_FRAMES"


@dataclass(frozen=True)
class RunReport:
    seed: int
    frames: int
    cpu_seconds: float
    wall_seconds: float
    tally: Tally

    @property
    def frames_per_second(self) -> float:
        """Per second of this process's CPU time (a busy machine's wall time says little)."""
        return self.frames / self.cpu_seconds if self.cpu_seconds > 0 else float("inf")

    def summary(self) -> str:
        t = self.tally
        states = ", ".join(f"{State(s).name} {n}" for s, n in sorted(t.frames_in_state.items()))
        checks = ", ".join(f"{k} {n}" for k, n in sorted(t.twin_checks.items()))
        return (f"seed {self.seed}: {self.frames} frames in {self.cpu_seconds:.1f} s CPU "
                f"({self.wall_seconds:.1f} s wall), {self.frames_per_second:,.0f} frames/s\n"
                f"  frames by drive state: {states}\n"
                f"  TORQUE_CMD {t.torque_frames} ({t.torque_running} RUNNING, "
                f"{t.torque_at_limit} torques at tau_max), runs started {t.runs_started}, "
                f"emergency stops {t.stops}, SYNC timeouts {t.timeouts}, "
                f"power cycles {t.power_cycles - 1}\n"
                f"  rejected frames compared with the twin: {checks}; "
                f"turned more cautious than the twin {t.cautious}")


class RandomFrameFailure(AssertionError):
    """A property failed in a run, at frame number `frame` (from 0); the message replays it."""

    def __init__(self, text: str, seed: int, frame: int) -> None:
        super().__init__(text)
        self.seed = seed
        self.frame = frame


def _describe(n: int, event: object, before: int, after: int, sent: list) -> str:
    if isinstance(event, Delivery):
        f = event.frame
        what = (f"{event.name:<14} id 0x{f.id:03X} dlc {f.dlc:<2} {f.data.hex()} "
                f"[{event.kind}{'' if event.to_twin else ', drive only'}]")
    else:
        what = str(event)
    out = " ".join(f"{s.id:03X}:{s.data[:s.dlc].hex()}" for s in sent)
    return (f"  #{n:<8} {what}  {State(before).name}->{State(after).name}"
            + (f"  sent {out}" if out else ""))


def run(seed: int, frames: int, make_drive: Callable[[], DriveUnderTest],
        q0: tuple[float, float], rates: Rates = Rates(),
        monitor: SafetyMonitor | None = None) -> RunReport:
    """`frames` frames (port calls not counted) into a drive and its twin; raises
    RandomFrameFailure on the first property that fails."""
    a, b = make_drive(), make_drive()
    b.copy_from(a)
    traffic = Traffic(seed, q0, rates)
    monitor = monitor or SafetyMonitor()
    recent: deque[str] = deque(maxlen=40)
    n = 0
    cpu0, wall0 = time.process_time(), time.perf_counter()
    event: object = None
    took_sync = False   # the port's timer: restarted by a SYNC the drive took (a TORQUE_CMD)
    sync_id, torque_id = traffic.proto.layout("SYNC").frame_id, \
        traffic.proto.layout("TORQUE_CMD").frame_id
    try:
        for event in traffic.events(a):
            before = a.state
            if type(event) is Delivery:
                out_a = a.receive(event.frame)
                out_b = b.receive(event.frame) if event.to_twin else []
                recent.append(_describe(n, event, before, a.state, out_a))
                if monitor.check(event, before, a, out_a, b, out_b):
                    b.copy_from(a)
                traffic.heard(out_a, event.frame)
                if event.frame.id == sync_id and any(f.id == torque_id for f in out_a):
                    took_sync = True
                n += 1
                if n >= frames:
                    break
            elif event is PERIOD_END:
                if not took_sync:   # a joint period without a SYNC taken
                    out_a, out_b = a.sync_timeout(), b.sync_timeout()
                    recent.append(_describe(n, "SYNC timeout (hdc_drive_sync_timeout)", before,
                                            a.state, out_a))
                    if monitor.check_port_call("the SYNC timeout", before, a, out_a, b, out_b):
                        b.copy_from(a)
                    traffic.heard(out_a)
                took_sync = False
            elif event is POWER_ON:
                a.power_on()
                b.copy_from(a)
                monitor.power_on()
                recent.append(_describe(n, event, before, a.state, []))
            elif event is BOOT:
                a.boot()
                b.boot()
                recent.append(_describe(n, event, before, a.state, []))
                if a.state not in (State.IDLE, State.ESTOP) or a.state != b.state:
                    raise PropertyViolation(f"booted into {State(a.state).name}")
    except PropertyViolation as violation:
        raise RandomFrameFailure(
            f"{violation}\n"
            f"seed {seed}, frame #{n} ({event}); replay: {SEED_VARIABLE}={seed} "
            f"{FRAMES_VARIABLE}={n + 1} .venv/bin/pytest tests/properties/test_random_frames.py\n"
            "the frames before it (drive state before->after, what it sent):\n"
            + "\n".join(recent), seed, n) from None
    return RunReport(seed=seed, frames=n, cpu_seconds=time.process_time() - cpu0,
                     wall_seconds=time.perf_counter() - wall0, tally=monitor.tally)
