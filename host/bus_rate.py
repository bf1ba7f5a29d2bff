"""Whether the bus carries the frames of a set of rates: the check behind `set ts`, `set
joint_ratio`, `load` and `run` in the console.

The drive sends and receives the cyclic frames of protocol/hdc.dbc at its own rates: the frames
whose DBC period is SYNC's (the joint cycle: SYNC, the joint measurements, TORQUE_CMD) once a
joint period, Ts / joint_ratio, and the frames whose period is the DBC's task period (FORCE_MEAS,
TASK_SETPOINT, DRIVE_STATUS) once a task period, Ts. The load is their worst-case bits
(protocol.bus_budget.worst_case_bits) per second over the DBC's bit rate; a set whose load is
above protocol.bus_budget.LOAD_LIMIT is refused, with the figures.

    check_rates(ts=0.001, joint_ratio=10)   # RateRefused: a 10000 Hz joint cycle, 540.5 % ...
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

from protocol.bus_budget import LOAD_LIMIT, budget

__all__ = ["RateRefused", "BusRates", "bus_rates", "check_rates"]

DBC_JOINT_RATIO = 10    # the DBC's periods: the joint cycle 1 ms, the task frames 10 ms


class RateRefused(ValueError):
    """The rates would load the bus beyond its budget; the message gives the figures."""


@dataclass(frozen=True)
class BusRates:
    bitrate: int                 # bit/s
    joint_bits: float            # worst-case bits sent once a joint period
    task_bits: float             # worst-case bits sent once a task period
    other_bits_per_s: float      # cyclic frames at other periods, at their DBC rates

    def load(self, ts: float, joint_ratio: int) -> float:
        """Share of the bus the cyclic frames take at task period ts [s] and joint_ratio."""
        return (self.joint_bits * joint_ratio / ts + self.task_bits / ts
                + self.other_bits_per_s) / self.bitrate

    def shortest_ts(self, joint_ratio: int, limit: float = LOAD_LIMIT) -> float:
        """The shortest task period [s] within the load limit at this joint_ratio."""
        room = limit * self.bitrate - self.other_bits_per_s
        return (self.joint_bits * joint_ratio + self.task_bits) / room


@lru_cache(maxsize=1)
def bus_rates() -> BusRates:
    b = budget()
    joint, task = b.joint_period_ms, b.joint_period_ms * DBC_JOINT_RATIO
    joint_bits = sum(r.bits for r in b.rows if r.period_ms == joint)
    task_bits = sum(r.bits for r in b.rows if r.period_ms == task)
    other = sum(r.bits * 1000.0 / r.period_ms for r in b.rows
                if r.period_ms is not None and r.period_ms not in (joint, task))
    return BusRates(bitrate=b.bitrate, joint_bits=joint_bits, task_bits=task_bits,
                    other_bits_per_s=other)


def check_rates(ts: float, joint_ratio: int, limit: float = LOAD_LIMIT) -> float:
    """The bus load of the rates (a fraction), or RateRefused when it is above the limit."""
    rates = bus_rates()
    ratio = int(joint_ratio)
    load = rates.load(ts, ratio)
    if load <= limit:
        return load
    shortest = rates.shortest_ts(ratio, limit)
    raise RateRefused(
        f"ts = {ts:g} s with joint_ratio = {ratio} is a {ratio / ts:.0f} Hz joint cycle: its "
        f"frames would take {100 * load:.1f} % of the {rates.bitrate / 1e6:g} Mbit/s bus (worst "
        f"case), over the budget of {100 * limit:.0f} % (`python -m protocol.bus_budget`); at "
        f"joint_ratio = {ratio} ts must be at least {shortest:.5g} s "
        f"({ratio / shortest:.0f} Hz joint cycle), or lower joint_ratio")
