"""CAN bus budget of protocol/hdc.dbc, counted with worst-case bit stuffing.

    python -m protocol.bus_budget        prints the table that protocol/README.md carries

A classic frame with an 11-bit ID and n data bytes has 8n + 47 bits including the 3-bit
interframe space, and at most floor((34 + 8n - 1) / 4) stuff bits (the 34 + 8n bits from
SOF to the CRC are stuffed, one stuff bit after every 4 in the worst case). The joint cycle
is SYNC's period; a frame with period T is sent joint_period / T times per joint cycle.
The highest joint rate is given two ways: with every period scaled with the joint cycle
(the task loop stays a fixed divider of the joint loop) and with the slower frames kept at
their DBC periods.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from cantools.database.can import Database

from protocol.dbc import load_database

LOAD_LIMIT = 0.60
CYCLE_MASTER = "SYNC"


def worst_case_bits(data_bytes: int) -> int:
    """Bits on the wire of a standard-ID classic CAN frame, worst-case stuffing, with IFS."""
    if not 0 <= data_bytes <= 8:
        raise ValueError(f"a classic CAN frame has 0..8 data bytes, not {data_bytes}")
    return 8 * data_bytes + 47 + (34 + 8 * data_bytes - 1) // 4


@dataclass(frozen=True)
class Row:
    frame_id: int
    name: str
    dlc: int
    period_ms: float | None  # None: event frame
    bits: int
    per_cycle: float         # frames per joint cycle


@dataclass(frozen=True)
class Budget:
    rows: tuple[Row, ...]
    bitrate: int
    joint_period_ms: float

    @property
    def bits_per_cycle(self) -> float:
        return sum(r.bits * r.per_cycle for r in self.rows)

    @property
    def joint_bits_per_cycle(self) -> float:
        """Bits of the frames sent every joint cycle (period = the joint period)."""
        return sum(r.bits * r.per_cycle for r in self.rows if r.period_ms == self.joint_period_ms)

    @property
    def load(self) -> float:
        """Fraction of the bus the cyclic frames use at the default cycle."""
        return self.bits_per_cycle / (self.bitrate * self.joint_period_ms / 1000.0)

    def max_joint_rate_scaled(self, limit: float) -> int:
        """Highest joint rate [Hz] with every period scaled together, at a load limit."""
        return math.floor(limit * self.bitrate / self.bits_per_cycle)

    def max_joint_rate_fixed_slow(self, limit: float) -> int:
        """Highest joint rate [Hz] with the slower frames kept at their DBC periods."""
        slow_bits_per_s = (self.bits_per_cycle - self.joint_bits_per_cycle) \
            * 1000.0 / self.joint_period_ms
        return math.floor((limit * self.bitrate - slow_bits_per_s) / self.joint_bits_per_cycle)


def budget(db: Database | None = None) -> Budget:
    db = db if db is not None else load_database()
    if db.buses and db.buses[0].baudrate:
        bitrate = int(db.buses[0].baudrate)
    else:
        raise ValueError("hdc.dbc has no Baudrate attribute")
    master = db.get_message_by_name(CYCLE_MASTER)
    if not master.cycle_time:
        raise ValueError(f"{CYCLE_MASTER} has no GenMsgCycleTime: it sets the joint cycle")
    joint = float(master.cycle_time)
    rows = tuple(
        Row(frame_id=m.frame_id, name=m.name, dlc=m.length,
            period_ms=float(m.cycle_time) if m.cycle_time else None,
            bits=worst_case_bits(m.length),
            per_cycle=joint / m.cycle_time if m.cycle_time else 0.0)
        for m in sorted(db.messages, key=lambda m: m.frame_id))
    return Budget(rows=rows, bitrate=bitrate, joint_period_ms=joint)


def _num(x: float) -> str:
    return f"{x:g}"


def format_budget(b: Budget) -> str:
    """The Markdown table and summary printed by `python -m protocol.bus_budget`."""
    lines = [
        "| ID | Frame | DLC | Period | Worst-case bits | Frames per joint cycle | Bits per joint cycle |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in b.rows:
        period = f"{_num(r.period_ms)} ms" if r.period_ms else "event"
        lines.append(f"| 0x{r.frame_id:03X} | {r.name} | {r.dlc} | {period} | {r.bits} | "
                     f"{_num(r.per_cycle)} | {_num(r.bits * r.per_cycle)} |")
    lines.append(f"| | **cyclic total** | | | | | **{_num(b.bits_per_cycle)}** |")
    joint_hz = 1000.0 / b.joint_period_ms
    lines += [
        "",
        f"Bit rate {b.bitrate} bit/s, joint cycle {_num(b.joint_period_ms)} ms ({CYCLE_MASTER} "
        f"period, {_num(joint_hz)} Hz); event frames are not in the cyclic load.",
        f"Cyclic load at the default cycle: {100 * b.load:.2f} % "
        f"(limit {100 * LOAD_LIMIT:.0f} %, {'within' if b.load < LOAD_LIMIT else 'OVER'} the limit).",
        f"Highest joint-cycle rate, all periods scaled with the joint cycle: "
        f"{b.max_joint_rate_scaled(LOAD_LIMIT)} Hz at 60 %, {b.max_joint_rate_scaled(1.0)} Hz at 100 %.",
        f"Highest joint-cycle rate, slower frames kept at their periods: "
        f"{b.max_joint_rate_fixed_slow(LOAD_LIMIT)} Hz at 60 %, "
        f"{b.max_joint_rate_fixed_slow(1.0)} Hz at 100 %.",
    ]
    return "\n".join(lines) + "\n"


def main() -> int:
    print(format_budget(budget()), end="")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
