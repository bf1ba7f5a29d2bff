"""The paper's Section 5 experiment end to end: `python -m hil.experiments.paper` (what `make demo` runs).

Three runs of hil/scenarios/paper_section5.toml against the firmware over CAN frames: the
dead-beat laws with Tr = Ts (Figs. 6-8), the discretised continuous-time laws with Tr = 5 ms
(Fig. 9), and the dead-beat laws read literally (integral of the force error, c = 0.05, the
plain sign function), to show what the paper's own laws do next to our two choices. Writes
figures, signal records, bus logs, metrics.json and a summary."""
from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable
from pathlib import Path

import can

import drivecore

from hil.bench.lockstep import Bench, BenchTiming, RunRecord
from hil.bench.firmware_config import RunVariant, firmware_config
from hil.bench.in_process_drive import InProcessDrive
from hil.bench.sync_bus import SynchronousBus
from hil.experiments.figures import force_figure, torque_figure, velocity_figure
from hil.experiments.metrics import run_metrics
from hil.experiments.progress import progress_bar
from hil.experiments.records import save_bus_log, save_signals
from hil.scenario import DEFAULT_SCENARIO, Scenario, load_scenario

# the paper's two runs (Figs. 6-8 and Fig. 9): the vcan/VM job, drive_timer and the tests run these
VARIANTS = (RunVariant("deadbeat", "deadbeat"), RunVariant("continuous", "continuous", 0.005))
# The dead-beat laws as the paper states them, where the default goes beyond it: the integral
# branch K_f4 of Fig. 4 integrates the force error F_d - F_c (not F_model - F_c), with
# c = K_f4 Ts^3 = 0.05, and u_s of eq. (16) is the plain relay -rho sgn(sigma) (no boundary
# layer: "no boundary layer was used around the sliding surface", Section 5).
PAPER_LITERAL = RunVariant("paper_literal", "deadbeat", controller=(
    ("boundary_layer_margin", 0.0), ("force_integral_mode", "error"),
    ("force_integral_weight", 0.05)))
# what `make demo` runs. Not the VM job (hil.bench.vcan runs VARIANTS): under QEMU's TCG each
# run there costs minutes, and a comparison of control laws says nothing new about the wire
DEMO_VARIANTS = VARIANTS + (PAPER_LITERAL,)


def run_loopback(scenario: Scenario, variant: RunVariant, *, precision: str = "f32",
                 timing: BenchTiming | None = None,
                 progress: Callable[[float], None] | None = None) -> RunRecord:
    """One run with the firmware in this process, called synchronously through a python-can
    bus (hil.bench.sync_bus): real frames, no thread hand-off."""
    fw = drivecore.load(precision)  # type: ignore[arg-type]
    scenario = variant.applied_to(scenario)   # the bench sees the settings the drive gets
    cfg = firmware_config(fw, scenario, variant)
    drive = InProcessDrive(None, cfg, fw)
    with SynchronousBus(drive, channel="hdc-loopback") as bench_bus:
        return Bench(scenario, bench_bus, timing=timing).run(progress)


def run_on_virtual_bus(scenario: Scenario, variant: RunVariant = VARIANTS[0]) -> RunRecord:
    """The same run the way the bench did it before the synchronous bus: python-can's virtual
    interface (a deep copy and a queue per frame) and the firmware served by its own thread.
    For the benchmark's side-by-side figure and the test that the wire changes nothing."""
    fw = drivecore.load("f32")
    cfg = firmware_config(fw, scenario, variant)
    channel = f"hdc-virtual-{id(cfg)}"
    with can.Bus(interface="virtual", channel=channel, receive_own_messages=False) as bench_bus, \
            can.Bus(interface="virtual", channel=channel, receive_own_messages=False) as fw_bus, \
            InProcessDrive(fw_bus, cfg, fw):
        return Bench(scenario, bench_bus).run()


def write_outputs(out: Path, records: dict[str, RunRecord]) -> dict[str, dict]:
    out.mkdir(parents=True, exist_ok=True)
    metrics = {}
    for name, rec in records.items():
        save_signals(rec, out / f"record_{name}.npz", out / f"record_{name}.csv")
        save_bus_log(rec, out / f"bus_{name}.log")
        metrics[name] = run_metrics(rec)
    if "deadbeat" in records:
        rec = records["deadbeat"]
        force_figure(rec, out / "fig6_force_deadbeat.png",
                     "Fig. 6: normal force, discrete-time controller (Tr = 10 ms)")
        velocity_figure(rec, out / "fig7_velocity_deadbeat.png",
                        "Fig. 7: tangential velocity, discrete-time controller (Tr = 10 ms)")
        torque_figure(rec, out / "fig8_torques_deadbeat.png",
                      "Fig. 8: joint torques, discrete-time controller (Tr = 10 ms)")
    if "continuous" in records:
        force_figure(records["continuous"], out / "fig9_force_continuous.png",
                     "Fig. 9: normal force, continuous-time controller (Tr = 5 ms)")
    if "paper_literal" in records:
        rec = records["paper_literal"]
        literal = "paper-literal laws (error integral, c = 0.05, relay)"
        force_figure(rec, out / "fig6_force_paper_literal.png", f"Normal force, {literal}")
        velocity_figure(rec, out / "fig7_velocity_paper_literal.png",
                        f"Tangential velocity, {literal}")
        torque_figure(rec, out / "fig8_torques_paper_literal.png", f"Joint torques, {literal}")
    (out / "metrics.json").write_text(json.dumps(metrics, indent=2) + "\n")
    return metrics


def _settles(samples: int | None) -> str:
    return (f"settles in {samples} samples" if samples is not None
            else "does not settle before its window ends")


def summary(metrics: dict[str, dict], records: dict[str, RunRecord]) -> str:
    lines = []
    for name, m in metrics.items():
        f, v, tq = m["force"], m["velocity"], m["torque"]
        rec = records[name]
        lines.append(
            f"{name:>13}: force rms {f['rms_error_N']:.3f} N, overshoot {f['step_overshoot_pct']:.1f} %,"
            f" {_settles(f['settle_samples'])} | velocity rms {v['rms_error_mps']:.4f} m/s,"
            f" overshoot {v['step_overshoot_pct']:.1f} %, {_settles(v['settle_samples'])}")
        lines.append(
            f"{'':>13}  torque peaks {tq['peak_Nm'][0]:.0f} / {tq['peak_Nm'][1]:.0f} N m, saturated "
            f"{tq['saturated_s'][0]:.3f} / {tq['saturated_s'][1]:.3f} s | contact lost "
            f"{m['contact_lost_s']:.3f} s | bus {m['bus']['frames']} frames, {m['bus']['load_pct']:.1f} %"
            f" load, {m['bus']['e2e_errors']} E2E errors | {rec.stop_reason},"
            f" {rec.t[-1] / rec.wall_time_s:.2g}x real time")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m hil.experiments.paper", description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", type=Path, default=DEFAULT_SCENARIO, help="scenario TOML")
    ap.add_argument("--out", type=Path, default=Path("out/paper"), help="output directory")
    args = ap.parse_args(argv)
    from hil.bench.firmware_config import BenchConfigError
    from hil.bench.in_process_drive import FirmwareError
    from hil.bench.lockstep import BenchError
    from hil.scenario import ScenarioError
    try:   # the scenario, then the firmware's verdict on every run, before any runs
        scenario = load_scenario(args.scenario)
        fw = drivecore.load("f32")
        for v in DEMO_VARIANTS:
            firmware_config(fw, scenario, v)
    except ScenarioError as e:           # its message names the file
        print(f"{ap.prog}: {e}", file=sys.stderr)
        return 2
    except BenchConfigError as e:
        print(f"{ap.prog}: --scenario {args.scenario}: {e}", file=sys.stderr)
        return 2
    except FileNotFoundError as e:       # the firmware library is not built
        print(f"{ap.prog}: {e}", file=sys.stderr)
        return 2
    print(f"Running {scenario.title or args.scenario} (loopback: firmware in-process, CAN frames "
          "on a python-can virtual bus)")
    try:
        records = {v.name: run_loopback(scenario, v, progress=progress_bar(v.name, sys.stdout))
                   for v in DEMO_VARIANTS}
    except (FirmwareError, BenchConfigError) as e:
        print(f"\n{ap.prog}: --scenario {args.scenario}: {e}", file=sys.stderr)
        return 2
    except BenchError as e:
        print(f"\n{ap.prog}: the run failed: {e}", file=sys.stderr)
        return 1
    try:
        metrics = write_outputs(args.out, records)
    except OSError as e:
        print(f"{ap.prog}: cannot write the outputs to --out {args.out}: {e}", file=sys.stderr)
        return 2
    print(summary(metrics, records))
    print(f"Figures, records, bus logs and metrics.json in {args.out}/")
    return 0


if __name__ == "__main__":
    sys.exit(main())
