"""`make bench`: speed figures measured side by side in one run, printed, never asserted.

- real-time factor of the loopback bench (simulated s per wall s), and of the plant alone,
  so the share of the bus, the protocol and the firmware is visible;
- the firmware core's task tick and joint tick, native, ns (build/native/core_bench);
- the bus load per joint cycle, from the DBC (worst-case stuffing) and as measured on the run."""
from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from protocol.bus_budget import budget

from hil.plant.contact_plant import ContactPlant
from hil.experiments.metrics import run_metrics
from hil.experiments.paper import VARIANTS, run_loopback
from hil.scenario import load_scenario

CORE_BENCH = Path(__file__).resolve().parents[2] / "build" / "native" / "core_bench"


def plant_only_rtf(repeats: int = 3) -> float:
    sc = load_scenario()
    n = int(round(sc.task.duration / sc.controller.joint_period))
    best = float("inf")
    for _ in range(repeats):
        plant = ContactPlant.from_scenario(sc)
        tau = plant.holding_torque()
        t0 = time.perf_counter()
        for _ in range(n):
            plant.measure()
            plant.step(tau, sc.controller.joint_period)
        best = min(best, time.perf_counter() - t0)
    return sc.task.duration / best


def core_ticks() -> dict[str, float]:
    if not CORE_BENCH.exists():
        raise SystemExit(f"{CORE_BENCH} is missing: run `make bench` (it builds it)")
    out = subprocess.run([str(CORE_BENCH)], check=True, capture_output=True, text=True).stdout
    return {k: float(v) for k, v in (line.split() for line in out.splitlines())}


def main() -> int:
    sc = load_scenario()
    walls = []
    for _ in range(3):
        rec = run_loopback(sc, VARIANTS[0])
        walls.append(rec.wall_time_s)
    wall = float(np.median(walls))
    m = run_metrics(rec)
    b = budget()
    ticks = core_ticks()
    plant_rtf = plant_only_rtf()
    print("benchmark (median of 3 runs each; figures, not assertions)")
    print(f"  loopback bench, paper task     real-time factor {sc.task.duration / wall:6.2f}x "
          f"({wall:.3f} s wall for {sc.task.duration} s simulated)")
    print(f"  plant alone (same steps)       real-time factor {plant_rtf:6.2f}x  "
          f"-> bus, protocol and firmware take {100 * (1 - (sc.task.duration / wall) / plant_rtf):.0f} % of the loopback time")
    print(f"  firmware core, native -O2      task tick {ticks['task_tick_ns']:7.1f} ns, "
          f"joint tick {ticks['joint_tick_ns']:6.1f} ns "
          f"(ratio {ticks['task_tick_ns'] / ticks['joint_tick_ns']:.1f})")
    print(f"                                 joint tick with joint-rate eq. (9) "
          f"{ticks['joint_tick_joint_rate_mapping_ns']:.1f} ns, with the full model "
          f"{ticks['joint_tick_full_model_ns']:.1f} ns")
    print(f"  bus per joint cycle (DBC)      {b.bits_per_cycle:.1f} bits worst case, "
          f"{100 * b.load:.2f} % of 1 Mbit/s")
    print(f"  bus measured on the run        {m['bus']['load_pct']:.2f} % "
          f"({m['bus']['frames']} frames)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
