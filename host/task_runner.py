"""Run a task file (a hil scenario TOML: surface, task profile, controller section) on a drive
from the host: what the console's `run` does.

1. The task's configuration becomes parameter values (hil.bench.firmware_config maps the scenario onto
   the firmware's hdc_config exactly as the bench does; the generated accessors read every
   parameter off it), and the ones that differ from the drive's are written (drive IDLE).
2. ARM, then START; the drive becomes RUNNING on a task cycle k0, which is t = 0.
3. The set-points follow the drive's cycle, not the wall clock: when TORQUE_CMD(k) shows the
   middle of a task period, the host sends the set-point of the next task instant, so it is
   in the drive before that tick however fast or slow the bench runs.
4. At the drive's cycle k0 + duration / T_joint (seen in its TORQUE_CMD), DISARM; the drive's
   supervision limit loosened for the run is put back, whatever ended it (Ctrl-C included);
   the frames seen up to that TORQUE_CMD (the task, on the drive's clock) are returned for the
   summary and `run --record`.
"""
from __future__ import annotations

import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import can

from hil.bench.lockstep import SYNC_MODULUS

from .drive_client import DriveClient, DriveError, DriveNotAnswering
from protocol.parameter_table import ParamSpec
from .parameters import all_params, by_id, by_name, format_value
from protocol.codec import Received

# The console is a desktop program, not a real-time host: under load its set-points can come
# late by tens of milliseconds (measured: a trace download beside a VM made the drive's
# default 50-cycle limit trip SETPOINT_LOST). A run allows 0.25 s; the drive still holds the
# last set-point meanwhile, and the measurement streams keep their own tight limits.
HOST_SETPOINT_AGE_CYCLES = 250.0
# How long the drive may take to answer ARM and START, in its own joint cycles (drive time: a
# slow bench is a paused world, not a refusal); the drive itself faults a START it could not
# act on after start_timeout cycles. Wall-clock time only tells a bench that stopped cycling.
ARM_CYCLES = 200
START_CYCLES = 3000
STALLED_S = 10.0


@dataclass
class TaskRun:
    messages: list[can.Message] = field(default_factory=list)
    completed: bool = False
    stop_reason: str = ""
    duration_s: float = 0.0
    wall_s: float = 0.0
    interrupted: bool = False      # Ctrl-C ended it (the drive was disarmed all the same)


def task_parameters(scenario_path: Path) -> dict[int, float]:
    """The drive parameter values a task file asks for (writable parameters only)."""
    import drivecore
    from hil.bench.firmware_config import RunVariant, firmware_config
    from hil.scenario import load_scenario
    fw = drivecore.load("f32")
    cfg = firmware_config(fw, load_scenario(scenario_path), RunVariant("task"))
    limits = fw.ffi.new("hdc_drive_limits *")
    fw.lib.hdc_drive_default_limits(cfg, limits)
    out: dict[int, float] = {}
    value = fw.ffi.new("float *")
    for p in all_params():
        if not p.read_only and fw.lib.hdc_param_get(cfg, limits, p.id, value):
            out[p.id] = float(value[0])
    return out


class TaskRunner:
    def __init__(self, client: DriveClient, scenario_path: Path) -> None:
        from hil.scenario import load_scenario
        self.client = client
        self.path = scenario_path
        self.scenario = load_scenario(scenario_path)
        c = self.scenario.controller
        self.ratio = c.joint_ratio
        self.tj = c.joint_period
        self.sign = 1.0 if self.scenario.task.direction == "ccw" else -1.0
        self._k0: int | None = None
        self._lock = threading.Lock()
        self._messages: list[can.Message] = []
        self._state: str | None = None
        self._t = 0.0
        self._cycles_seen = 0              # TORQUE_CMD frames: the drive's clock as heard here
        self.started = threading.Event()   # set once the drive is RUNNING, or the start failed
        self.ran = False                   # the drive became RUNNING for this run
        self.restore: list[tuple[ParamSpec, float]] = []   # the operator's values, put back
        self.restored: list[tuple[ParamSpec, float]] = []  # ... and those that were
        self._cycles_total = round(self.scenario.task.duration / self.tj)
        self._ended = threading.Event()    # the drive's clock reached the task's end

    def configure(self, progress: Callable[[str], None] = lambda s: None, *,
                  gains: bool = False) -> list[tuple[str, str, str]]:
        """Write the task's parameters that differ from the drive's; returns the changes.

        The task defines its rates, geometry, model and B0 (its start pose): those are always
        written. The live gains stay as the operator tuned them unless `gains` is set."""
        state = self.client.state() or self.client.wait_state(("IDLE", "FAULT", "ESTOP", "ARMED",
                                                                "RUNNING"), 2.0)
        if state != "IDLE":
            raise DriveError(f"the drive is {state}: a task starts from IDLE "
                             + ("(`clear` the fault first)" if state in ("FAULT", "ESTOP")
                                else "(`disarm` first)"))
        from .bus_rate import check_rates
        changes = []
        wanted = task_parameters(self.path)
        check_rates(wanted[by_name("ts").id], int(wanted[by_name("joint_ratio").id]))
        age = by_name("setpoint_max_age")
        wanted[age.id] = max(wanted[age.id], HOST_SETPOINT_AGE_CYCLES)
        for pid, want in wanted.items():
            spec = by_id(pid)
            assert spec is not None
            if spec.live and not gains and not spec.name.startswith("b0_") and spec is not age:
                continue
            have = self.client.read(spec)
            if have != want:
                self.client.write(spec, want)
                note = " (for this run only: the host is not real-time)" if spec is age else ""
                if spec is age:
                    self.restore.append((spec, have))
                changes.append((spec.name, format_value(spec, have),
                                format_value(spec, want) + note))
                progress(f"{spec.name}: {format_value(spec, have)} -> {format_value(spec, want)}")
        return changes

    def _setpoint(self, t: float) -> None:
        task = self.scenario.task
        self.client.send("TASK_SETPOINT", {"force_axes": 2, "f_d": task.force_desired_at(t),
                                           "v_d": self.sign * task.velocity_desired_at(t)})

    def _on_frame(self, msg: can.Message, rx: object) -> None:
        if not self._ended.is_set():   # the task's frames: up to TORQUE_CMD(k0 + its cycles)
            self._messages.append(msg)
        if not isinstance(rx, Received) or rx.name != "TORQUE_CMD":
            return
        self._cycles_seen += 1
        cycle = int(rx.signals["cycle"])
        state = int(rx.signals["drive_state"])
        if state == 2 and self._k0 is None:
            self._k0 = cycle
        if self._k0 is not None and (cycle - self._k0) % SYNC_MODULUS >= self._cycles_total:
            self._t = self._cycles_total * self.tj
            self._ended.set()          # DISARM now, not at the next look of the main loop
        half = self.ratio // 2
        if cycle % self.ratio != half:
            return
        if self._k0 is None:
            self._setpoint(0.0)        # until RUNNING the set-point of t = 0 keeps coming
        else:
            n = (cycle - self._k0) % SYNC_MODULUS
            self._t = n * self.tj
            self._setpoint((n + self.ratio - half) * self.tj)

    def _await_state(self, wanted: str, cycles: int) -> None:
        """Wait until the drive reports `wanted`, for `cycles` of its joint cycles; a bench
        that is slow only takes longer. DriveError when the drive stays in another state or
        leaves for FAULT or ESTOP, DriveNotAnswering when its cycles stop coming."""
        start = self._cycles_seen
        seen, moved = start, time.monotonic()
        while (state := self.client.state()) != wanted:
            if state in ("FAULT", "ESTOP"):
                status = self.client.last_status or {}
                raise DriveError(f"the drive went {state} (fault bits "
                                 f"0x{int(status.get('fault_bits', 0)):04X}) instead of {wanted}: "
                                 "`status` says why")
            now = time.monotonic()
            if self._cycles_seen != seen:
                seen, moved = self._cycles_seen, now
            elif now - moved > STALLED_S:
                raise DriveNotAnswering(f"no TORQUE_CMD for {STALLED_S:g} s while waiting for "
                                        f"{wanted}: is the bench (SYNC) running?")
            if seen - start > cycles:
                raise DriveError(f"the drive stayed {state} for {cycles} cycles (wanted {wanted})")
            time.sleep(0.005)

    def run(self, progress: Callable[[float, Received | None], None] | None = None,
            stop: threading.Event | None = None) -> TaskRun:
        """Run the task; Ctrl-C (KeyboardInterrupt) in the calling thread ends it like a stop,
        with TaskRun.interrupted set: the drive is disarmed and the loosened limit put back."""
        out = TaskRun(duration_s=self.scenario.task.duration)
        wall0 = time.monotonic()
        self.client.add_listener(self._on_frame)
        try:
            self._start_and_follow(out, progress, stop)
        except KeyboardInterrupt:
            out.interrupted = True
            out.stop_reason = f"interrupted (Ctrl-C) at t = {self._t:.3f} s"
        finally:
            self.started.set()
            self.client.remove_listener(self._on_frame)   # first: nothing may keep it attached
            self._wind_up(out)
        out.messages = list(self._messages)
        out.wall_s = time.monotonic() - wall0
        return out

    def _start_and_follow(self, out: TaskRun,
                          progress: Callable[[float, Received | None], None] | None,
                          stop: threading.Event | None) -> None:
        self._setpoint(0.0)
        time.sleep(0.05)
        self.client.command("ARM")
        self._await_state("ARMED", ARM_CYCLES)
        self.client.command("START")
        self._await_state("RUNNING", START_CYCLES)
        self.ran = True
        self.started.set()
        while not self._ended.is_set():
            if stop is not None and stop.is_set():
                out.stop_reason = "stopped by the operator"
                return
            state = self.client.state()
            if state != "RUNNING":
                out.stop_reason = f"the drive left RUNNING for {state} at t = {self._t:.3f} s"
                return
            if progress is not None:
                progress(self._t / self.scenario.task.duration, None)
            self._ended.wait(0.05)
        out.completed = True
        out.stop_reason = "completed"

    def _wind_up(self, out: TaskRun) -> None:
        """DISARM, wait for the drive to leave RUNNING, put back what the run loosened. Runs
        to its end: a Ctrl-C typed meanwhile is noted, not obeyed (a half-done clean-up would
        leave the drive with the run's limits)."""
        steps = [self._disarm, self._await_disarmed] + [
            (lambda o, spec=spec, value=value: self._put_back(o, spec, value))
            for spec, value in self.restore]
        for step in steps:
            while True:
                try:
                    step(out)
                    break
                except KeyboardInterrupt:
                    out.interrupted = True     # again: the step is done all the same

    def _disarm(self, out: TaskRun) -> None:
        try:
            self.client.command("DISARM")
        except DriveError as e:   # the run's own outcome stays the error; this is added
            out.stop_reason = (f"{out.stop_reason or 'stopped'}; DISARM not confirmed: {e} "
                               "(use `disarm`, or the emergency stop)")

    def _await_disarmed(self, out: TaskRun) -> None:
        try:
            self.client.wait_state(("IDLE", "FAULT", "ESTOP"), 2.0)
        except DriveError:
            pass

    def _put_back(self, out: TaskRun, spec: ParamSpec, value: float) -> None:
        try:                     # a supervision limit loosened for the run only
            self.client.write(spec, value)
            if (spec, value) not in self.restored:
                self.restored.append((spec, value))
        except DriveError as e:
            out.stop_reason += f"; {spec.name} not restored to {format_value(spec, value)}: {e}"
