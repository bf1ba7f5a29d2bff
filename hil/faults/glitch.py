"""Glitches (issue 17): one good frame with a wrong value -- a JOINT1_MEAS velocity spike, a
TASK_SETPOINT spike -- in the paper task, and whether the loop comes back.

A glitch is a WireFaults glitch (hil.bench.wire_faults): the signal offset (or set) in the
first `frames` frames of its id from joint cycle `cycle` of the task, re-encoded with a valid
E2E header. The glitch comes within the paper task (1.5 s); the run goes on OBSERVE_AFTER_S
longer (at rest, pressing), so a glitch in the task's last cycle still has the stated time to
recover or fault. The outcome is judged against the same run without it (the lockstep
bench is deterministic, sensor noise included, so the two runs are the same up to the glitch):

- recovered after r task cycles: from task cycle (glitch + r) to the end of the run, at every
  task sample, the normal force is within the paper task's force band (1 N,
  hil.experiments.metrics.FORCE_STEP) of the unglitched run's and the tangential velocity
  within its velocity band (0.02 m/s), the plant in contact in every joint cycle, no torque at
  its limit, and the drive RUNNING to the end;
- stopped: the drive faulted to zero torque; `to_zero` is the number of joint cycles from the
  glitch to the first zero-torque TORQUE_CMD;
- sustained: neither, and still saturated in the run's last task period -- what issue 17
  found: a limit cycle between the torque limits to the end of the run. Never acceptable.
- unfinished: neither, not saturated at the end, but outside the bands: never acceptable
  either (the run's extra OBSERVE_AFTER_S is the longest stated recovery time).

`python -m hil.faults.glitch` prints the sweep table of the README."""
from __future__ import annotations

import argparse
import dataclasses
import multiprocessing
import os
import sys
from collections.abc import Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass
from functools import lru_cache
from typing import Any

import can
import numpy as np

import drivecore

from hil.bench.firmware_config import firmware_config
from hil.bench.in_process_drive import InProcessDrive
from hil.bench.lockstep import RUNNING, Bench, RunRecord
from hil.bench.sync_bus import SynchronousBus
from hil.bench.wire_faults import Glitch, WireFaultBus, WireFaults
from hil.experiments.metrics import FORCE_STEP, VELOCITY_STEP
from hil.experiments.paper import VARIANTS
from hil.scenario import Scenario, load_scenario

VARIANT = VARIANTS[0]          # the dead-beat laws, Figs. 6-8
SATURATION_WEIGHT = int(drivecore.load("f32").lib.HDC_DRIVE_SATURATION_WEIGHT)
FORCE_BAND = FORCE_STEP[4]     # N
VELOCITY_BAND = VELOCITY_STEP[4]   # m/s
# the glitches: JOINT1_MEAS velocity +1, +3, +10 rad/s, and set-point spikes to the
# ends of TASK_SETPOINT's ranges (hdc.dbc; a drive with set-point limits refuses beyond its own)
VELOCITY_GLITCHES = (1.0, 3.0, 10.0)
SPIKE_FRAMES = 3               # task frames a set-point spike lasts (30 ms, as in the issue)


@dataclass(frozen=True)
class Stated:
    """What is stated (README, "Saturation and anti-windup"; tests/saturation): a glitch
    recovers within `recover` task cycles or faults to zero torque within `stop` joint cycles."""
    recover: int
    stop: int


# by the drive's plausibility checks: with them (the defaults), and opened to the widest
# ranges, where set-points up to the wire's ends (3.28 m/s: 8 times the task's speed) reach
# the loop and take longer to recover from; a fault comes when the saturation bucket passes
# saturation_max_cycles (150), which a paused saturation reaches later than one in a row
STATED = {True: Stated(recover=30, stop=250), False: Stated(recover=100, stop=250)}
# how the run comes to rest after the paper task: v_d down in 0.1 m/s steps 20 ms apart
# (one step to 0 asks the dead-beat loop for more than the actuators have)
STOPPING = ((0.00, 0.3), (0.02, 0.2), (0.04, 0.1), (0.06, 0.0))   # (s after the task, m/s)
# the run goes on this long after the paper task (at rest, pressing): the longest stated
# recovery, so every glitch of the task has it whole
OBSERVE_AFTER_S = 1.5


@dataclass(frozen=True)
class GlitchOutcome:
    glitch: Glitch
    recovered: int | None      # task cycles from the glitch to recovery; None: did not
    stopped: bool              # the drive faulted to zero torque
    to_zero: int | None        # joint cycles from the glitch to the first zero torque
    fault_bits: int
    saturated_cycles: int      # joint cycles with a torque at its limit or the task cut
    longest_saturation: int    # the drive's saturation bucket at its fullest, in cycles
    contact_lost_s: float
    value_rejected: bool       # the drive refused the glitched frame (plausibility)
    stop_reason: str
    saturated_at_end: bool = True   # a saturated cycle in the run's last task period
    plausibility: bool = True       # the drive's plausibility checks were on

    @property
    def sustained(self) -> bool:
        """Still saturated at the end although the supervision had time to act."""
        return self.recovered is None and not self.stopped and self.saturated_at_end

    @property
    def unfinished(self) -> bool:
        return self.recovered is None and not self.stopped and not self.sustained

    def as_dict(self) -> dict[str, object]:
        out = asdict(self)
        out["glitch"] = self.glitch._asdict()
        out["sustained"] = self.sustained
        out["unfinished"] = self.unfinished
        return out


@lru_cache(maxsize=1)
def _paper_task() -> Scenario:
    return VARIANT.applied_to(load_scenario())


@lru_cache(maxsize=1)
def _scenario() -> Scenario:
    """The scenario a glitch run runs: the paper task, then OBSERVE_AFTER_S more at rest on
    the surface (v_d = 0, the last force held): sliding on at 0.4 m/s would take the arm most
    of the way round the circle, into poses the task never meant."""
    sc = _paper_task()
    task = sc.task
    return dataclasses.replace(sc, task=dataclasses.replace(
        task, duration=task.duration + OBSERVE_AFTER_S,
        velocity_desired_steps=task.velocity_desired_steps
        + tuple((task.duration + t, v) for t, v in STOPPING)))


def plausibility_parameters() -> list[tuple[int, float]]:
    """(id, value) writes that open the drive's plausibility checks on measurements and
    set-points (parameters on limits.plausible.*) to the widest the table allows, so a glitch
    reaches the controller: the drive as it was without them. Empty when it has none."""
    from protocol.parameter_table import load_parameters
    out = []
    for p in load_parameters():
        if p.read_only or not p.field.startswith("limits.plausible."):
            continue
        widest = p.min if p.field.split(".")[-1].split("[")[0].endswith("_min") else p.max
        out.append((p.id, float(widest)))
    return out


def drive_limits(fw: drivecore.Firmware, cfg: Any, plausibility: bool = True,
                 limits: dict[str, int] | None = None) -> Any:
    """hdc_drive_limits * for a run: the defaults, the plausibility checks opened when
    `plausibility` is False (hdc_params_write, the drive's own checks), then `limits` fields."""
    lim = fw.ffi.new("hdc_drive_limits *")
    fw.lib.hdc_drive_default_limits(cfg, lim)
    if not plausibility:
        why = fw.ffi.new("hdc_status *")
        for pid, value in plausibility_parameters():
            res = fw.lib.hdc_params_write(cfg, lim, pid, value, why)
            if res not in (0, 1):   # 1: unknown here -- a drive without that check
                raise RuntimeError(f"the drive refuses parameter {pid} = {value} ({res})")
    for name, value in (limits or {}).items():
        setattr(lim, name, value)
    return lim


def _run(faults: WireFaults, limits: dict[str, int] | None = None, plausibility: bool = True
         ) -> tuple[RunRecord, list[int], int, int]:
    """The lockstep run; per recorded cycle the drive's saturated bits, its fault bits, its
    value rejects. `limits`: hdc_drive_limits fields to set over the defaults;
    `plausibility` False: the drive's plausibility checks opened (drive_limits)."""
    fw = drivecore.load("f32")
    scenario = _scenario()
    cfg = firmware_config(fw, scenario, VARIANT)
    lim = drive_limits(fw, cfg, plausibility, limits)
    drive = InProcessDrive(None, cfg, fw, limits=lim)
    saturated: list[int] = []
    handle = drive.handle
    sync_id = drive.fw.lib.HDC_CAN_ID_SYNC

    def watched(msg: can.Message) -> list[can.Message]:
        out = handle(msg)
        if msg.arbitration_id == sync_id:
            saturated.append(int(drive.drive.last_cmd.saturated))
        return out

    drive.handle = watched  # type: ignore[method-assign]
    with WireFaultBus(SynchronousBus(drive, channel="hdc-glitch"), faults) as bus:
        rec = Bench(scenario, bus).run()
        start = bus.running_cycle
    # the record starts at the RUNNING cycle (t = 0); `saturated` at the pre-roll's first SYNC
    sat = saturated[start:start + len(rec.t)] if start is not None else []
    return rec, sat, int(drive.drive.fault_bits), int(drive.drive.value_rejects)


@lru_cache(maxsize=2)
def nominal(plausibility: bool = True) -> RunRecord:
    """The unglitched run every glitch is judged against."""
    return _run(WireFaults(), plausibility=plausibility)[0]


def judge(glitch: Glitch, rec: RunRecord, saturated: Sequence[int], fault_bits: int,
          rejects: int, reference: RunRecord, plausibility: bool = True) -> GlitchOutcome:
    ratio = int(round(rec.task_period / rec.joint_period))
    g0 = glitch.cycle
    n = len(rec.t)
    tau0 = np.all(np.abs(rec.tau_cmd) < 1e-9, axis=1)
    stopped_at = np.nonzero((rec.drive_state != RUNNING) & (np.arange(n) >= g0))[0]
    stopped = bool(stopped_at.size) and rec.stop_reason.startswith("drive left RUNNING")
    to_zero = None
    if stopped:
        zero_at = np.nonzero(tau0 & (np.arange(n) >= stopped_at[0]))[0]
        to_zero = int((zero_at[0] if zero_at.size else stopped_at[0]) - g0)
    recovered = None
    if rec.stop_reason == "completed" and n == len(reference.t):
        at_limit = np.any(np.abs(rec.tau_cmd) >= rec.torque_limit - 0.02, axis=1)
        bad = (np.abs(rec.force_normal - reference.force_normal) > FORCE_BAND) \
            | (np.abs(rec.velocity_tangential - reference.velocity_tangential) > VELOCITY_BAND)
        bad[np.arange(n) % ratio != 0] = False      # judged at the task samples, like the bounds
        open_ = rec.contact_open_s if rec.contact_open_s is not None else np.ones(n)
        bad |= (open_ > 0) | at_limit | (np.asarray(saturated[:n]) != 0 if len(saturated) >= n
                                          else False)
        bad[:g0] = False
        last_bad = np.nonzero(bad)[0]
        if not last_bad.size:
            recovered = 0
        else:
            first_good = int(last_bad[-1]) + 1
            if first_good < n:
                recovered = -(-(first_good - g0) // ratio)     # whole task cycles, rounded up
    sat_count = int(np.count_nonzero(np.asarray(saturated[g0:]))) if saturated else 0
    lost = float(np.sum(rec.contact_open_s[g0:])) if rec.contact_open_s is not None else float("nan")
    tail = saturated[max(g0, n - ratio):n] if len(saturated) >= n else [1]
    at_end = bool(any(tail)) or bool(np.any(np.abs(rec.tau_cmd[-ratio:]) >=
                                            rec.torque_limit - 0.02))
    return GlitchOutcome(glitch, recovered, stopped, to_zero, fault_bits, sat_count,
                         peak_saturation(saturated[g0:], SATURATION_WEIGHT), lost, rejects > 0,
                         rec.stop_reason,
                         at_end, plausibility)


def peak_saturation(saturated: Sequence[int], weight: int) -> int:
    """The fullest the drive's saturation bucket got, in saturated cycles (the drive's rule,
    supervise_saturation in firmware/drive/drive.c: + weight per saturated cycle, - 1 per other
    one); the drive faults when it exceeds saturation_max_cycles."""
    level = peak = 0
    for s in saturated:
        level = level + weight if s else max(0, level - 1)
        peak = max(peak, level)
    return -(-peak // weight)


def run_glitch(glitch: Glitch, limits: dict[str, int] | None = None,
               plausibility: bool = True) -> GlitchOutcome:
    rec, saturated, bits, rejects = _run(WireFaults(glitches=(glitch,)), limits, plausibility)
    return judge(glitch, rec, saturated, bits, rejects, nominal(plausibility), plausibility)


def _run_one(job: tuple[Glitch, bool]) -> GlitchOutcome:
    return run_glitch(job[0], plausibility=job[1])


def velocity_glitch(offset: float, cycle: int) -> Glitch:
    return Glitch("JOINT1_MEAS", "velocity", cycle, offset=offset)


def setpoint_spike(signal: str, value: float, cycle: int) -> Glitch:
    return Glitch("TASK_SETPOINT", signal, cycle, value=value, frames=SPIKE_FRAMES)


def spike_values(plausibility: bool = True) -> tuple[tuple[str, float], ...]:
    """Where a set-point spike goes: the ends of the drive's set-point ranges (its parameter
    limits: what it still accepts) with its plausibility checks, else the ends of what
    TASK_SETPOINT carries (hdc.dbc) within the parameter table's widest ranges."""
    from hil.bench.wire_faults import _layouts
    message = _layouts()["TASK_SETPOINT"].message
    ends = {n: [float(message.get_signal_by_name(n).minimum),
                float(message.get_signal_by_name(n).maximum)] for n in ("f_d", "v_d")}
    fw = drivecore.load("f32")
    cfg = firmware_config(fw, _scenario(), VARIANT)
    lim = drive_limits(fw, cfg, plausibility)
    try:
        p = lim.plausible
        ends["f_d"] = [max(ends["f_d"][0], float(p.f_d_min)), min(ends["f_d"][1], float(p.f_d_max))]
        ends["v_d"] = [max(ends["v_d"][0], -float(p.v_d_max)), min(ends["v_d"][1], float(p.v_d_max))]
    except AttributeError:
        pass    # a drive without set-point limits: the wire's ranges
    return tuple((n, v) for n in ("f_d", "v_d") for v in (ends[n][1], ends[n][0]))


def sweep_glitches(task_cycles: Iterable[int], joint_cycles: Iterable[int] = (),
                   offsets: Sequence[float] = VELOCITY_GLITCHES, spikes: bool = True,
                   plausibility: bool = True) -> list[Glitch]:
    """Velocity glitches at every cycle given, set-point spikes (sent in task cycles only) at
    the task cycles."""
    task_cycles = list(task_cycles)
    cycles = sorted(set(task_cycles) | set(joint_cycles))
    out = [velocity_glitch(o, c) for o in offsets for c in cycles]
    if spikes:
        out += [setpoint_spike(s, v, c) for s, v in spike_values(plausibility)
                for c in task_cycles]
    return out


def run_all(glitches: Sequence[Glitch], jobs: int = 1,
            plausibility: bool = True) -> list[GlitchOutcome]:
    nominal(plausibility)
    jobs_ = [(g, plausibility) for g in glitches]
    if jobs <= 1:
        return [_run_one(j) for j in jobs_]
    with ProcessPoolExecutor(jobs, mp_context=multiprocessing.get_context("fork")) as pool:
        return list(pool.map(_run_one, jobs_, chunksize=8))


def verdict(o: GlitchOutcome) -> str | None:
    """Why an outcome breaks what is stated; None when it does not."""
    where = f"{label(o.glitch)} at cycle {o.glitch.cycle}"
    if o.sustained:
        return f"{where}: sustained ({o.stop_reason}; {o.longest_saturation} saturated cycles)"
    if o.unfinished:
        return f"{where}: neither recovered nor faulted by the end of the run {len_s(o)}"
    stated = STATED[o.plausibility]
    if o.recovered is not None and o.recovered > stated.recover:
        return f"{where}: recovered only after {o.recovered} task cycles"
    if o.stopped and (o.to_zero is None or o.to_zero > stated.stop):
        return f"{where}: zero torque only after {o.to_zero} joint cycles"
    return None


def len_s(o: GlitchOutcome) -> str:
    return f"({o.longest_saturation} saturated cycles)"


def bench_cases() -> list[tuple[Glitch, bool]]:
    """The fault bench's glitch cases (`make faults`): the issue's spikes at t = 0.300 s (a
    task cycle) and 0.305 s (a joint cycle between), the set-point spikes at 0.300 s, with the
    drive's plausibility checks and without."""
    out = []
    for plausible in (True, False):
        out += [(g, plausible) for g in sweep_glitches([300], [305], plausibility=plausible)]
    return out


def run_cases(cases: Sequence[tuple[Glitch, bool]], jobs: int = 1) -> list[GlitchOutcome]:
    for p in {p for _, p in cases}:
        nominal(p)
    if jobs <= 1:
        return [_run_one(c) for c in cases]
    with ProcessPoolExecutor(jobs, mp_context=multiprocessing.get_context("fork")) as pool:
        return list(pool.map(_run_one, cases, chunksize=2))


def label(g: Glitch) -> str:
    if g.value is not None:
        return f"{g.frame} {g.signal} = {g.value:g} for {g.frames} frames"
    return f"{g.frame} {g.signal} {g.offset:+g}"


def table(outcomes: Sequence[GlitchOutcome], ratio: int = 10) -> str:
    """One row per glitch kind and cycle class (task cycles, the cycles between)."""
    rows: dict[tuple[str, str], list[GlitchOutcome]] = {}
    for o in outcomes:
        where = "task" if o.glitch.cycle % ratio == 0 else "joint"
        rows.setdefault((label(o.glitch), where), []).append(o)
    lines = ["| Glitch | Cycles | Runs | Recovered | Task cycles to recover (max) | "
             "Faulted | Joint cycles to zero torque (max) | Unfinished | "
             "Sustained | Saturation, peak of the drive's count | Contact lost, s (max) |",
             "|" + "---|" * 11]
    for (name, where), group in rows.items():
        rec = [o.recovered for o in group if o.recovered is not None]
        stop = [o.to_zero for o in group if o.stopped and o.to_zero is not None]
        lines.append(
            f"| {name} | {where} | {len(group)} | {len(rec)} | {max(rec) if rec else '-'} | "
            f"{sum(o.stopped for o in group)} | {max(stop) if stop else '-'} | "
            f"{sum(o.unfinished for o in group)} | {sum(o.sustained for o in group)} | "
            f"{max(o.longest_saturation for o in group)} | "
            f"{max(o.contact_lost_s for o in group):.3f} |")
    return "\n".join(lines) + "\n"


def paper_task_cycles() -> tuple[list[int], list[int]]:
    """Every task cycle of the paper task, and one joint cycle between each two, its place
    in the task period stepping through 1 .. ratio-1 (every phase of the joint loop)."""
    sc = _paper_task()
    ratio = sc.controller.joint_ratio
    n = int(round(sc.task.duration / sc.controller.joint_period))
    task = list(range(0, n, ratio))
    joint = [c + 1 + (k % (ratio - 1)) for k, c in enumerate(task)] if ratio > 1 else []
    return task, joint


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m hil.faults.glitch",
                                 description=__doc__.splitlines()[0])
    ap.add_argument("--every", type=int, default=1,
                    help="every N-th task period of the paper task (default: every one)")
    ap.add_argument("--no-plausibility", action="store_true",
                    help="open the drive's plausibility checks (as a drive without them)")
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    args = ap.parse_args(argv)
    task, joint = paper_task_cycles()
    step = max(1, args.every)
    plausible = not args.no_plausibility
    outcomes = run_all(sweep_glitches(task[::step], joint[::step], plausibility=plausible),
                       max(1, args.jobs), plausibility=plausible)
    print(table(outcomes), end="")
    bad = [o for o in outcomes if o.sustained]
    for o in bad[:20]:
        print(f"sustained: {label(o.glitch)} at cycle {o.glitch.cycle}: {o.stop_reason}",
              file=sys.stderr)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
