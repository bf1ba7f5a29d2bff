"""The cases of the fault bench: one fault kind at one rate and seed on the frames the drive
computes from (or a measurement delay), each a paper-task run."""
from __future__ import annotations

from dataclasses import dataclass

from hil.bench.wire_faults import WireFaults

# The frames the bench sends the drive every cycle or task cycle (DRIVE_COMMAND only before
# RUNNING, when the faults have not started).
FRAMES = ("SYNC", "JOINT1_MEAS", "JOINT2_MEAS", "FORCE_MEAS", "TASK_SETPOINT")
# (kind, replay age): a replay from 16 frames back is the one the 4-bit counter cannot tell
# from the next frame; 15 the one it took for "one lost"; 160 a task period of the 1 kHz
# frames (for the 100 Hz ones it is older than the run: those become losses)
KINDS: tuple[tuple[str, int], ...] = (
    ("drop", 1), ("late", 1), ("duplicate", 1), ("replay", 1), ("replay", 2), ("replay", 15),
    ("replay", 16), ("replay", 17), ("replay", 160), ("corrupt", 1), ("reorder", 1))
RATES = (0.001, 0.01, 0.05)
# seeds per rate: most faults come from the highest rate, where one run injects ~240
SEEDS = {0.001: 3, 0.01: 5, 0.05: 50}
DELAYS = (1, 2, 3)   # measurement delay, joint cycles, on the joint measurements
DELAY_FRAMES = ("JOINT1_MEAS", "JOINT2_MEAS")


@dataclass(frozen=True)
class FaultCase:
    """One run: `kind` at `rate` on `frames` (a FAULT_KINDS entry), or kind "delay":
    `delay_cycles` of measurement delay on the joint frames."""

    kind: str
    rate: float
    seed: int
    replay_age: int = 1
    delay_cycles: int = 0
    frames: tuple[str, ...] = FRAMES

    @property
    def label(self) -> str:
        """The table's row: the kind, with a replay's age or a delay's cycles."""
        if self.kind == "replay":
            return f"replay age {self.replay_age}"
        if self.kind == "delay":
            return f"meas. delay {self.delay_cycles}"
        return self.kind

    def faults(self) -> WireFaults:
        if self.kind == "delay":
            return WireFaults.from_dict({"measurement_delay_cycles": self.delay_cycles,
                                         "delay_frames": list(DELAY_FRAMES),
                                         "seed": self.seed})
        return WireFaults.from_dict({self.kind: {f: self.rate for f in self.frames},
                                     "replay_age": self.replay_age, "seed": self.seed})


def default_cases() -> list[FaultCase]:
    """`make faults`: every kind at every rate with SEEDS[rate] seeds, and the delays."""
    cases = [FaultCase(kind, rate, seed, age) for rate in RATES
             for seed in range(SEEDS[rate]) for kind, age in KINDS]
    cases += [FaultCase("delay", 0.0, 0, delay_cycles=d) for d in DELAYS]
    return cases


def quick_cases(seed: int = 0, rate: float = 0.05) -> list[FaultCase]:
    """A small run (a few thousand faults): every kind once at `rate`, one delay."""
    return [FaultCase(kind, rate, seed, age) for kind, age in KINDS] + \
        [FaultCase("delay", 0.0, seed, delay_cycles=1)]
