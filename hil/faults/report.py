"""The fault bench's table and JSON: the cases summed per kind (hil.faults: the definitions)."""
from __future__ import annotations

import statistics
from collections.abc import Iterable
from dataclasses import asdict, dataclass, field
from typing import Any

from hil.faults.cases import RATES
from hil.faults.run import CaseResult

REQUIRED_INJECTED = 100_000     # issue 14: at least this many faults in one `make faults`


@dataclass
class KindRow:
    """One kind (a replay with its age, a delay with its cycles), summed over its cases."""

    label: str
    runs: int = 0
    injected: int = 0
    running: int = 0
    by_e2e: int = 0
    by_value: int = 0
    by_supervision: int = 0
    accepted: int = 0
    valid: int = 0
    acted_on: int = 0
    undecided: int = 0
    delayed: int = 0
    stops: int = 0
    time_to_zero: list[int] = field(default_factory=list)
    within_bounds: dict[str, list[int]] = field(default_factory=dict)  # rate: [met, runs]

    def add(self, r: CaseResult) -> None:
        self.runs += 1
        for name in ("injected", "running", "by_e2e", "by_value", "by_supervision", "accepted",
                     "valid", "acted_on", "undecided", "delayed"):
            setattr(self, name, getattr(self, name) + getattr(r, name))
        self.stops += r.stopped
        if r.time_to_zero is not None:
            self.time_to_zero.append(r.time_to_zero)
        met = self.within_bounds.setdefault(_rate(r.case.rate), [0, 0])
        met[0] += r.within_bounds
        met[1] += 1

    @property
    def detected(self) -> int:
        return self.by_e2e + self.by_value + self.by_supervision


def _rate(rate: float) -> str:
    return f"{rate:g}" if rate else "-"


@dataclass
class FaultReport:
    rows: list[KindRow]
    total: KindRow
    cases: list[CaseResult]
    elapsed_s: float = 0.0
    jobs: int = 1

    @property
    def ok(self) -> bool:
        """Nothing acted on and no faulty frame taken."""
        return self.total.acted_on == 0 and self.total.accepted == 0

    def as_dict(self) -> dict[str, Any]:
        def row(k: KindRow) -> dict[str, Any]:
            out = asdict(k)
            ttz = k.time_to_zero
            out["detected"] = k.detected
            out["time_to_zero"] = {"runs": len(ttz), "min": min(ttz, default=None),
                                   "median": statistics.median(ttz) if ttz else None,
                                   "max": max(ttz, default=None)}
            return out
        return {"rows": [row(k) for k in self.rows], "total": row(self.total),
                "ok": self.ok, "required_injected": REQUIRED_INJECTED,
                "elapsed_s": round(self.elapsed_s, 1), "jobs": self.jobs,
                "cases": [c.as_dict() for c in self.cases]}


def summarise(results: Iterable[CaseResult], elapsed_s: float = 0.0, jobs: int = 1) -> FaultReport:
    results = list(results)
    rows: dict[str, KindRow] = {}
    total = KindRow("total")
    for r in results:
        rows.setdefault(r.case.label, KindRow(r.case.label)).add(r)
        total.add(r)
    return FaultReport(list(rows.values()), total, results, elapsed_s, jobs)


def format_table(report: FaultReport) -> str:
    """The table `make faults` prints (and the README shows)."""
    rates = [_rate(r) for r in RATES]
    head = ("| Kind | Runs | Injected (running) | Detected: E2E / value / supervision | "
            "Accepted | Acted on | Stops | To zero torque, cycles (median / max) | "
            f"Within bounds at {' / '.join(rates)} |")
    lines = [head, "|" + "---|" * 9]
    for k in [*report.rows, report.total]:
        ttz = k.time_to_zero
        to_zero = (f"{statistics.median(ttz):g} / {max(ttz)}" if ttz else "-")
        bounds = " / ".join(
            f"{k.within_bounds[r][0]}/{k.within_bounds[r][1]}" if r in k.within_bounds else "-"
            for r in rates)
        if k.label.startswith("meas. delay"):
            bounds = " / ".join(f"{m}/{n}" for m, n in k.within_bounds.values())
            injected, detected = f"0 ({k.delayed} frames delayed)", "-"
            accepted = acted = "-"
        else:
            injected = f"{k.injected} ({k.running})"
            detected = f"{k.by_e2e} / {k.by_value} / {k.by_supervision}"
            accepted = f"{k.accepted}" + (f" (+{k.valid} valid)" if k.valid else "")
            acted = str(k.acted_on)
        name = f"**{k.label}**" if k is report.total else k.label
        lines.append(f"| {name} | {k.runs} | {injected} | {detected} | {accepted} | {acted} | "
                     f"{k.stops} | {to_zero} | {bounds} |")
    t = report.total
    lines.append("")
    lines.append(f"{t.injected} faults injected ({t.running} while the drive was RUNNING), "
                 f"{t.detected} detected, {t.acted_on} acted on, {t.accepted} faulty frames "
                 f"taken; {t.undecided} losses at the run's end not judged; {t.runs} runs in "
                 f"{report.elapsed_s:.0f} s on {report.jobs} processes.")
    return "\n".join(lines) + "\n"
