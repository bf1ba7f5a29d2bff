"""`make bench`: speed figures measured side by side in one run, printed, never asserted.

- the lockstep loopback bench on the paper task (median of 3 runs): real-time factor on the
  synchronous in-process bus, and, side by side, on python-can's threaded virtual bus (the
  previous wire), so the ratio is measured, not remembered;
- the host cost of one joint cycle of that run (p50/p99/max, µs: plant, codec, bus and the
  firmware call together);
- the plant alone (the same steps with a fixed torque), compiled and, side by side, run as
  plain Python (numba's py_func: the same source);
- the codec alone: frames/s encode and decode of one cycle's frames, precompiled layouts
  against the cantools path;
- the integrator's energy drift with friction and damping off, at the default step;
- the firmware core's task tick and joint tick, native, ns (build/native/core_bench);
- the bus load per joint cycle, from the DBC (worst-case stuffing) and as measured on the run.
"""
from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from protocol.bus_budget import budget
from protocol.codec_benchmark import codec_speed

from hil.bench.lockstep import RunRecord
from hil.experiments.metrics import run_metrics
from hil.experiments.paper import VARIANTS, run_loopback, run_on_virtual_bus
from hil.plant.contact_plant import ContactPlant
from hil.plant.energy_drift import energy_drift
from hil.scenario import Scenario, load_scenario

CORE_BENCH = Path(__file__).resolve().parents[2] / "build" / "native" / "core_bench"


def plant_rtf(scenario: Scenario, repeats: int = 3) -> float:
    """Simulated seconds per wall second of the plant alone over the paper task's cycles."""
    n = int(round(scenario.task.duration / scenario.controller.joint_period))
    best = float("inf")
    for _ in range(repeats):
        plant = ContactPlant.from_scenario(scenario)
        tau = plant.holding_torque()
        t0 = time.perf_counter()
        for _ in range(n):
            plant.measure()
            plant.step(tau, scenario.controller.joint_period)
        best = min(best, time.perf_counter() - t0)
    return scenario.task.duration / best


def plain_python_plant_rtf() -> float:
    """plant_rtf with numba switched off (NUMBA_DISABLE_JIT): the same source run by CPython,
    in a subprocess so this process keeps its compiled kernels."""
    code = ("from hil.experiments.benchmark import plant_rtf; from hil.scenario import "
            "load_scenario; print(plant_rtf(load_scenario(), repeats=1))")
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    out = subprocess.run([sys.executable, "-c", code], env=env, check=True, capture_output=True,
                         text=True).stdout
    return float(out.split()[-1])


def core_ticks() -> dict[str, float]:
    if not CORE_BENCH.exists():
        raise SystemExit(f"{CORE_BENCH} is missing: run `make bench` (it builds it)")
    out = subprocess.run([str(CORE_BENCH)], check=True, capture_output=True, text=True).stdout
    return {k: float(v) for k, v in (line.split() for line in out.splitlines())}


def _median_run(runs: list[RunRecord]) -> RunRecord:
    return sorted(runs, key=lambda r: r.wall_time_s)[len(runs) // 2]


def main() -> int:
    sc = load_scenario()
    run_loopback(sc, VARIANTS[0])          # warm: compiled plant loaded, firmware loaded
    sync_runs = [run_loopback(sc, VARIANTS[0]) for _ in range(3)]
    virtual_runs = [run_on_virtual_bus(sc) for _ in range(3)]
    rec, old = _median_run(sync_runs), _median_run(virtual_runs)
    rtf, old_rtf = sc.task.duration / rec.wall_time_s, sc.task.duration / old.wall_time_s
    cost_us = rec.cycle_cost_ns / 1e3
    fast_plant = plant_rtf(sc)
    slow_plant = plain_python_plant_rtf()
    codec = codec_speed()
    drift = energy_drift()
    m = run_metrics(rec)
    b = budget()
    ticks = core_ticks()
    print("benchmark (one machine, one run; figures, not assertions)")
    print(f"  lockstep loopback, paper task  real-time factor {rtf:7.1f}x  (median of 3: "
          f"{rec.wall_time_s * 1e3:.0f} ms wall for {sc.task.duration} s simulated)")
    print(f"    same task, threaded virtual bus  {old_rtf:7.1f}x  -> the synchronous bus is "
          f"{rtf / old_rtf:.1f}x faster")
    print(f"  host cost per joint cycle      p50 {np.percentile(cost_us, 50):6.1f} us  "
          f"p99 {np.percentile(cost_us, 99):6.1f} us  max {cost_us.max():7.1f} us  "
          f"(of a {sc.controller.joint_period * 1e6:.0f} us joint period; plant + codec + bus + "
          "firmware call)")
    print(f"  plant alone, compiled          real-time factor {fast_plant:7.1f}x  (plain Python, "
          f"same source: {slow_plant:.1f}x -> {fast_plant / slow_plant:.0f}x)")
    print(f"  codec, one cycle's frames      encode {codec.encode_fps / 1e3:7.1f} kframes/s, "
          f"decode {codec.decode_fps / 1e3:7.1f} kframes/s  (cantools path: "
          f"{codec.reference_encode_fps / 1e3:.1f} / {codec.reference_decode_fps / 1e3:.1f}"
          f" -> {codec.encode_fps / codec.reference_encode_fps:.0f}x / "
          f"{codec.decode_fps / codec.reference_decode_fps:.0f}x)")
    for case in drift:
        print(f"  energy drift, {case.name:<17}worst {case.worst:8.2e}, final {case.final:8.2e} "
              f"of the peak kinetic energy, 1 s at dt = 0.1 ms (friction and dampers off)")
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
    from hil.campaign.spec import CAMPAIGNS_DIR, load_campaign
    from hil.campaign.throughput import throughput_lines
    for line in throughput_lines(load_campaign(CAMPAIGNS_DIR / "paper_robustness.toml")):
        print(f"  {line}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
