"""One case of the fault bench: the paper task on the lockstep bench, the case's faults on the
wire, the drive and its twin at the other end (hil.faults.twin)."""
from __future__ import annotations

import time
from dataclasses import asdict, dataclass, field
from functools import lru_cache
from typing import Any

import drivecore

from hil.bench.firmware_config import firmware_config
from hil.bench.lockstep import Bench
from hil.bench.sync_bus import SynchronousBus
from hil.bench.wire_faults import DELAY, WireFaultBus
from hil.experiments.metrics import run_metrics
from hil.experiments.paper import VARIANTS
from hil.experiments.task_bounds import PAPER_BOUNDS, bound_violations
from hil.faults.cases import FaultCase
from hil.faults.twin import TwinDrives
from hil.scenario import Scenario, load_scenario

# The paper task's bounds but its E2E error count, which the bench breaks on purpose.
FAULT_BOUNDS = tuple(b for b in PAPER_BOUNDS if b[0] != "bus.e2e_errors")
VARIANT = VARIANTS[0]      # the dead-beat laws, the paper's Figs. 6-8


@dataclass
class CaseResult:
    """What one case measured (hil.faults: the definitions)."""

    case: FaultCase
    injected: int
    running: int
    by_e2e: int
    by_value: int
    by_supervision: int
    accepted: int
    valid: int
    acted_on: int
    undecided: int
    delayed: int                       # frames that carried an old reading (measurement delay)
    stopped: bool                      # the drive left RUNNING on its own supervision
    stop_faults: int
    time_to_zero: int | None
    within_bounds: bool
    violations: list[str]
    stop_reason: str
    per_frame: dict[str, dict[str, int]]
    acted: list[dict[str, Any]] = field(default_factory=list)
    wall_s: float = 0.0

    def as_dict(self) -> dict[str, Any]:
        out = asdict(self)
        out["case"] = {**asdict(self.case), "label": self.case.label}
        return out


@lru_cache(maxsize=1)
def _scenario() -> Scenario:
    return VARIANT.applied_to(load_scenario())


def run_case(case: FaultCase, *, reseal: bool = False) -> CaseResult:
    """Run one case; `reseal` plants the defect of the tests (TwinDrives)."""
    wall0 = time.perf_counter()
    fw = drivecore.load("f32")
    scenario = _scenario()
    twin = TwinDrives(firmware_config(fw, scenario, VARIANT), fw, reseal=reseal)
    with WireFaultBus(SynchronousBus(twin, channel="hdc-faults"), case.faults(),
                      observer=twin) as bus:
        twin.cycle = lambda: bus.syncs
        record = Bench(scenario, bus).run()
        delayed = sum(bus.report().get(DELAY, {}).values())
    v = twin.finish()
    metrics = run_metrics(record)
    violations = bound_violations(metrics, FAULT_BOUNDS)
    return CaseResult(
        case=case, injected=v.injected, running=v.running, by_e2e=v.by_e2e,
        by_value=v.by_value, by_supervision=v.by_supervision, accepted=v.accepted,
        valid=v.valid, acted_on=v.acted_on, undecided=v.undecided, delayed=delayed,
        stopped=v.stop_cycle is not None, stop_faults=v.stop_faults,
        time_to_zero=v.time_to_zero, within_bounds=not violations, violations=violations,
        stop_reason=record.stop_reason, per_frame=v.per_frame, acted=v.acted[:20],
        wall_s=time.perf_counter() - wall0)
