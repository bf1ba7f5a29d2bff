"""Real-time mode: the bench follows a drive that keeps its own time (the cycle master:
`hdc-drive --mode master`, a board on can0, or hil.bench.drive_timer), and the plant runs in
wall-clock time.

On each SYNC(k) the bench answers at once with the measurements of cycle k (in task cycles
also the force and the set-point), sampled from the plant as it stands at that instant; when
TORQUE_CMD(k) comes it integrates the plant over the next joint period with it (the timing
model of the lockstep bench: the torque of cycle k drives cycle k+1), so the plant work is
off the path from SYNC to answer. If a torque does not come before the next SYNC, or the
drive skipped slots, the plant first catches up with the wall clock using the last torque
(what a power stage does). Nothing waits for anything: late answers are the drive's deadline
misses, late torques reach the plant late. Timing figures are facts about the machine:
reported, never asserted.

The loop allocates nothing that grows: the record and the latency samples are preallocated,
frames are not logged (the bus load is counted instead), so it can run with the garbage
collector off (hil.bench.follower runs it as a real-time process).

    python -m hil.bench.realtime [--soak-s 60] [--out out/realtime]

runs it on this host, where the kernel has no SocketCAN: hil.bench.drive_timer (the firmware
on its own 1 kHz timer) and hil.bench.follower, two processes joined by python-can's
udp_multicast bus; the paper task, then a soak; prints the figures."""
from __future__ import annotations

import argparse
import dataclasses
import json
import os
import random
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import can
import numpy as np

from protocol.bus_budget import worst_case_bits
from protocol.codec import EncodeError, FrameRejected, Protocol, ProtocolError

from hil.bench.bench_frames import DriveCommands, PlantFrames
from hil.bench.lockstep import DRIVE_STATES, RUNNING, SYNC_MODULUS, BenchError, RunRecord
from hil.bench.realtime_process import LatencyRecord
from hil.experiments.task_bounds import bound_violations
from hil.plant.contact_plant import ContactPlant
from hil.scenario import DEFAULT_SCENARIO, Scenario

IDLE, ARMED = 0, 1
SAMPLED = ("q", "qdot", "force_normal", "velocity_tangential", "contact_force", "in_contact",
           "tip")   # the record's columns taken from the plant at a SYNC
DISARM, ARM, START = 0, 1, 2
BENCH_TAG = "bench"   # on udp_multicast what we send comes back to us: we drop it by this tag


class NeverRunning(BenchError):
    """The drive never started; `result` holds the timing figures of what happened."""

    def __init__(self, text: str, result: RealtimeResult) -> None:
        super().__init__(text)
        self.result = result


@dataclass
class RealtimeResult:
    record: RunRecord
    answer_latency_us: dict[str, Any]    # SYNC received (kernel stamp) -> answer sent
    wake_latency_us: dict[str, Any]      # SYNC received (kernel stamp) -> the loop has it
    sync_to_torque_us: dict[str, Any]    # SYNC received -> TORQUE_CMD received (kernel stamps)
    syncs: int = 0
    answered: int = 0
    stale_syncs: int = 0          # SYNCs older than the answer deadline when read: not answered
    late_answers: int = 0         # answers sent after the answer deadline
    torques_missing: int = 0      # answered cycles whose TORQUE_CMD did not come before the next SYNC
    catch_up_steps: int = 0       # joint periods the plant integrated with the last torque
    held_rows: int = 0            # record rows of cycles not sampled, holding the last sample
    plant_lag_max_s: float = 0.0  # how far the plant was behind the wall clock at a SYNC
    bus_load_pct: float = 0.0     # worst-case bits of every frame seen, over the run's span

    def figures(self) -> dict[str, Any]:
        return {k: v for k, v in dataclasses.asdict(self).items() if k != "record"}


class RealtimeBench:
    """The follower: plant, force sensor and host on `bus`, answering the drive's SYNCs."""

    def __init__(self, scenario: Scenario, bus: can.BusABC, *,
                 stop_answering_after: int | None = None, hold_plant: bool = False,
                 answer_deadline_s: float | None = None, silence_timeout_s: float = 1.0,
                 linger_cycles: int = 5, own_tag: str | None = None,
                 log_torques: bool = False) -> None:
        """`answer_deadline_s`: a SYNC read later than this after it arrived belongs to a cycle
        the drive has closed: it is not answered (default: 80 % of the joint period, the
        drive's default deadline). `silence_timeout_s`: no frame for that long ends the run.
        `linger_cycles`: SYNCs still read after the drive left RUNNING (a latched fault shows).
        `own_tag`: the channel tag of what we send, for buses that hand it back to us."""
        self.scenario = scenario
        self.bus = bus
        self.proto = Protocol()
        self.plant = ContactPlant.from_scenario(scenario)
        self.tj = scenario.controller.joint_period
        self.ratio = scenario.controller.joint_ratio
        self.sign = 1.0 if scenario.task.direction == "ccw" else -1.0
        self.stop_answering_after = stop_answering_after
        self.hold_plant = hold_plant  # brakes stay on: timing and fault tests need no motion
        self.answer_deadline_s = answer_deadline_s if answer_deadline_s is not None \
            else 0.8 * self.tj
        self.silence_timeout_s = silence_timeout_s
        self.linger_cycles = linger_cycles
        self.own_tag = own_tag
        self.torque_log: list[tuple[int, int, float, float]] | None = [] if log_torques else None
        self.n_task = int(round(scenario.task.duration / self.tj))
        self._frames = PlantFrames(self.proto)
        self._command = DriveCommands(self.proto)
        torque = self.proto.layout("TORQUE_CMD").signal_names
        self._torque_at = tuple(torque.index(n) for n in ("drive_state", "cycle", "tau1", "tau2"))
        self._e2e_at = self.proto.layout("DRIVE_STATUS").signal_names.index("e2e_errors")
        ids = {n: self.proto.message(n).frame_id for n in ("SYNC", "TORQUE_CMD", "DRIVE_STATUS")}
        self._sync_id, self._torque_id, self._status_id = (ids["SYNC"], ids["TORQUE_CMD"],
                                                           ids["DRIVE_STATUS"])
        n = self.n_task
        self._rec = {
            "t": np.arange(n) * self.tj, "q": np.zeros((n, 2)), "qdot": np.zeros((n, 2)),
            "tau_cmd": np.zeros((n, 2)), "tau_applied": np.zeros((n, 2)),
            "drive_state": np.zeros(n, dtype=np.int64), "force_normal": np.zeros(n),
            "force_desired": np.zeros(n), "velocity_tangential": np.zeros(n),
            "velocity_desired": np.zeros(n), "contact_force": np.zeros(n),
            "in_contact": np.zeros(n, dtype=np.bool_), "tip": np.zeros((n, 2)),
            "contact_open_s": np.zeros(n)}   # summed over each period's plant steps
        for name, column in self._rec.items():
            if name != "t":   # touch every page now (calloc maps them lazily): no page fault later
                column.fill(0)
        task = scenario.task
        for i in range(n):   # the set-points are known in advance: no work in the loop
            self._rec["force_desired"][i] = task.force_desired_at(i * self.tj)
            self._rec["velocity_desired"][i] = task.velocity_desired_at(i * self.tj)
        capacity = n + 100_000   # pre-roll and lingering included
        self.answer_latency = LatencyRecord(capacity)
        self.wake_latency = LatencyRecord(capacity)
        self.sync_to_torque = LatencyRecord(capacity)
        self._tau = np.zeros(2)
        self._open_seen = 0        # the plant's open-contact steps already in the record
        self.bench_e2e_errors = 0
        self.drive_e2e_errors = 0

    def warm_up(self) -> None:
        """Run every code path of the loop once before timing matters (compiled plant code,
        the codec's encoders), on a throwaway plant and protocol state."""
        plant = ContactPlant.from_scenario(self.scenario)
        plant.step(np.zeros(2), self.tj)
        plant.outputs()
        PlantFrames(Protocol()).frames(plant.measure(), self.scenario.task, 0.0, self.sign, True)

    def _send(self, msg: can.Message) -> int:
        if self.own_tag is not None:
            msg.channel = self.own_tag
        self.bus.send(msg)
        return worst_case_bits(msg.dlc)

    def _record_row(self, i: int, m: Any) -> None:
        out = self.plant.outputs()
        rec = self._rec
        rec["q"][i] = out.q
        rec["qdot"][i] = out.qdot
        rec["force_normal"][i] = m.normal_force
        rec["velocity_tangential"][i] = self.sign * float(out.tangent @ out.tip_velocity)
        rec["contact_force"][i] = out.contact_force
        rec["in_contact"][i] = out.in_contact
        rec["tip"][i] = out.tip_position
        if self.hold_plant and not out.in_contact:   # held off the surface: the whole period
            rec["contact_open_s"][i] = self.tj

    def _count_open(self, tj: float) -> None:
        """The time out of contact of the plant step just taken, into the row of the period it
        integrated (the plant's time counts the periods since t = 0)."""
        now = self.plant.open_steps
        row = int(self.plant.time / tj + 0.5) - 1
        if 0 <= row < self.n_task:
            self._rec["contact_open_s"][row] += (now - self._open_seen) * self.plant.dt
        self._open_seen = now

    def run(self, timeout_s: float = 120.0) -> RealtimeResult:
        proto, bus, tj, ratio, task = self.proto, self.bus, self.tj, self.ratio, self.scenario.task
        n_task, tag = self.n_task, self.own_tag
        i_state, i_cycle, i_tau1, i_tau2 = self._torque_at
        tau = self._tau
        rec = self._rec
        state = IDLE
        syncs = answered = stale = late = missing = catch_up = 0
        lag_max = 0.0
        bits = 0
        t_first_sync = t_last_sync = 0.0
        k0: int | None = None
        wall0 = 0.0
        rows = 0                   # rows of the record written
        held = 0                   # rows that repeat the previous sample
        pending_row = -1           # row whose following period the plant has not integrated
        last_k = -1                # last SYNC answered
        k_seen = -1                # last SYNC read (answered or not) ...
        i_seen = 0                 # ... and its cycle since k0, counted past the counter's wrap
        last_stamp = 0.0           # its kernel receive stamp (CLOCK_REALTIME)
        last_mono = 0.0            # the same instant on CLOCK_MONOTONIC
        last_m = None
        torque_seen = True         # the TORQUE_CMD of the last answered SYNC came
        last_task_k = -ratio       # SYNC cycle of the last answer with force and set-point
        left_running_at: int | None = None
        lingered = 0
        stop_reason = ""
        t_end = time.monotonic() + timeout_s
        while True:
            if time.monotonic() > t_end:
                stop_reason = stop_reason or f"timed out after {timeout_s:g} s"
                break
            msg = bus.recv(timeout=self.silence_timeout_s)
            if msg is None:
                if syncs:
                    stop_reason = stop_reason or "the drive stopped sending SYNC"
                    break
                continue
            if tag is not None and msg.channel == tag:
                continue   # our own frame, handed back by the bus
            bits += worst_case_bits(msg.dlc)
            aid = msg.arbitration_id
            if aid != self._sync_id and aid != self._torque_id and aid != self._status_id:
                continue   # the host's and the drive's other frames are not the plant's business
            try:
                values = proto.decode_values(msg)[1]
            except FrameRejected:
                self.bench_e2e_errors += 1
                continue
            except ProtocolError:
                continue
            if aid == self._status_id:
                self.drive_e2e_errors = int(values[self._e2e_at])
                continue
            if aid == self._torque_id:
                state, cyc = int(values[i_state]), int(values[i_cycle])
                if self.torque_log is not None:
                    self.torque_log.append((cyc, state, values[i_tau1], values[i_tau2]))
                if cyc == last_k:
                    torque_seen = True
                    self.sync_to_torque.add(int((msg.timestamp - last_stamp) * 1e9))
                if k0 is None and state == RUNNING:
                    # the drive runs from cycle k0 = t 0: the SYNC it answers was sampled at
                    # rest (brakes on); its row is the record's first
                    k0 = cyc
                    i_seen = (k_seen - cyc) % SYNC_MODULUS
                    wall0 = last_mono - ((last_k - cyc) % SYNC_MODULUS) * tj
                    if last_m is not None:
                        self._record_row(0, last_m)
                    rows, pending_row = 1, 0
                if k0 is None:
                    continue
                i = i_seen - (k_seen - cyc) % SYNC_MODULUS   # the cycle this torque answers
                if i < 0:
                    continue
                if i < n_task:
                    rec["tau_cmd"][i, 0] = values[i_tau1]
                    rec["tau_cmd"][i, 1] = values[i_tau2]
                    rec["drive_state"][i] = state
                if state != RUNNING:
                    tau[0] = tau[1] = 0.0
                    if left_running_at is None:
                        left_running_at = i
                        stop_reason = (f"drive left RUNNING for {DRIVE_STATES.get(state, state)}"
                                       f" at t = {i * tj:.3f} s")
                    continue
                tau[0], tau[1] = values[i_tau1], values[i_tau2]
                if cyc == last_k and pending_row == i and not self.hold_plant:
                    rec["tau_applied"][i] = tau
                    self.plant.step(tau, tj)   # TORQUE_CMD(k) drives the period after SYNC(k)
                    self._count_open(tj)
                    pending_row = -1
                continue
            # ---------------------------------------------------------------- SYNC(k)
            k = int(values[0])
            syncs += 1
            # cycles since k0 by the gaps between SYNCs: a soak of 60 s and more outlasts the
            # 60000-cycle counter
            if k_seen >= 0:
                i_seen += (k - k_seen) % SYNC_MODULUS
            k_seen = k
            self.wake_latency.add(int((time.time() - msg.timestamp) * 1e9))
            if left_running_at is not None:
                lingered += 1
                if lingered > self.linger_cycles:
                    break
            if time.time() - msg.timestamp > self.answer_deadline_s:
                stale += 1   # the drive has closed this cycle: answer the next one in time
                continue
            if self.stop_answering_after is not None and answered >= self.stop_answering_after:
                continue
            t_task = 0.0
            i = -1
            if k0 is not None:
                i = i_seen
                if i >= n_task:
                    stop_reason = stop_reason or "completed"
                    break
                t_task = i * tj
                now_mono = time.monotonic() - (time.time() - msg.timestamp)
                # the drive's grid: its SYNCs come late (wake-up, transport), never early, so
                # the earliest arrival marks it
                wall0 = min(wall0, now_mono - i * tj)
                if left_running_at is None and not self.hold_plant:
                    # the plant in wall-clock time: periods without a torque, or slots the drive
                    # skipped, are integrated with the last torque before sampling; a SYNC up
                    # to 3/4 of a period late is still its own slot
                    slot = int((now_mono - wall0) / tj + 0.25) * tj
                    while self.plant.time + 0.5 * tj < slot:
                        if pending_row >= 0:
                            rec["tau_applied"][pending_row] = tau
                            pending_row = -1
                        self.plant.step(tau, tj)
                        self._count_open(tj)
                        catch_up += 1
                    lag_max = max(lag_max, now_mono - wall0 - self.plant.time)
            if not torque_seen:
                missing += 1
            m = self.plant.measure()
            command = None
            if k0 is None and syncs >= 3 * ratio and syncs % max(ratio, 5) == 0:
                # enable once the streams have been fresh for a while, then start (the drive
                # begins on its next task cycle); a refused command is simply sent again
                command = ARM if state == IDLE else (START if state == ARMED else None)
            # task frames on task cycles, or as soon as possible when a SYNC let go or missed
            # carried them (the drive's force and set-point ages count its cycles, not ours)
            task_frames = k % ratio == 0 or (k - last_task_k) % SYNC_MODULUS >= ratio
            if task_frames:
                last_task_k = k
            proto.open_cycle(k)   # the answers to SYNC(k) are the frames of cycle k
            try:
                if command is not None:
                    bits += self._send(self._command(command))
                for frame in self._frames.frames(m, task, t_task, self.sign, task_frames):
                    bits += self._send(frame)
            except EncodeError as e:
                stop_reason = f"plant left the protocol's range at t = {t_task:.3f} s: {e}"
                break
            latency = time.time() - msg.timestamp
            self.answer_latency.add(int(latency * 1e9))
            if latency > self.answer_deadline_s:
                late += 1
            answered += 1
            torque_seen = False
            last_k, last_stamp, last_m = k, msg.timestamp, m
            last_mono = time.monotonic() - (time.time() - msg.timestamp)
            if t_first_sync == 0.0:
                t_first_sync = msg.timestamp
            t_last_sync = msg.timestamp
            if k0 is not None and left_running_at is None:
                if i > rows:   # cycles not sampled (SYNCs let go): the last sample held
                    for key in SAMPLED:
                        rec[key][rows:i] = rec[key][rows - 1]
                    held += i - rows
                self._record_row(i, m)   # after the answer: off the SYNC-to-answer path
                rows = i + 1
                pending_row = i
        try:
            self._send(self._command(DISARM))
        except can.CanError:
            pass
        n = rows
        arrays = {key: v[:n] for key, v in rec.items()}
        record = RunRecord(**arrays, joint_period=tj, task_period=self.scenario.controller.ts,
                           torque_limit=min(self.scenario.controller.tau_max),
                           bench_e2e_errors=self.bench_e2e_errors,
                           drive_e2e_errors=self.drive_e2e_errors,
                           stop_reason=stop_reason if stop_reason != "completed" or n >= n_task
                           else f"ended after {n} of {n_task} cycles")
        span = max(t_last_sync - t_first_sync, tj)
        result = RealtimeResult(
            record, self.answer_latency.figures_us(), self.wake_latency.figures_us(),
            self.sync_to_torque.figures_us(),
            syncs=syncs, answered=answered, stale_syncs=stale, late_answers=late,
            torques_missing=missing, catch_up_steps=catch_up, held_rows=held,
            plant_lag_max_s=lag_max,
            bus_load_pct=100.0 * bits / (1_000_000 * span))
        if k0 is None and self.stop_answering_after is None:
            raise NeverRunning(
                "the drive (cycle master) never reached RUNNING "
                f"({syncs} SYNCs seen, last state {DRIVE_STATES.get(state, state)}): is the "
                "drive running as cycle master on this bus, and answered in time (see the "
                "latency figures)?", result)
        return result


# ---------------------------------------------------------------------- this host, two processes
def _cpus() -> tuple[int | None, int | None]:
    """The drive on one CPU, the follower on another, when there are two to choose from."""
    cpus = sorted(os.sched_getaffinity(0))
    return (cpus[0], cpus[-1]) if len(cpus) >= 2 else (None, None)


def run_pair(follower_argv: list[str], drive_argv: list[str], out: Path, *,
             timeout_s: float) -> dict[str, Any]:
    """The follower process, then (once it is set up and waiting) the drive process; the
    drive is stopped (SIGTERM: zero torque, statistics written) when the follower is done.
    Returns what both wrote: out/follower.json and out/drive.json."""
    for stale in ("follower.json", "drive.json", "record.npz"):   # never report a previous run
        (out / stale).unlink(missing_ok=True)
    follower = subprocess.Popen(follower_argv, stdout=subprocess.PIPE, text=True)
    assert follower.stdout is not None
    try:
        if follower.stdout.readline().strip() != "ready":   # set up, waiting for the first SYNC
            follower.kill()
            follower.wait(timeout=10)
            return {"drive": None, "follower": {
                "failed": f"the follower did not start (exit code {follower.returncode}; its "
                          "messages are above)", "process": {}}}
        drive = subprocess.Popen(drive_argv)
        failed = None
        try:
            follower.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            failed = f"the follower did not finish within {timeout_s:.0f} s"
        finally:
            if follower.poll() is None:
                follower.kill()
                follower.wait(timeout=10)
            drive.send_signal(signal.SIGTERM)
            try:
                drive.wait(timeout=10)
            except subprocess.TimeoutExpired:
                drive.kill()
    finally:
        follower.stdout.close()
    if failed is None and follower.returncode not in (0, 1):
        failed = f"the follower ended with exit code {follower.returncode} (its messages are above)"
    figures: dict[str, Any] = {}
    for name in ("drive", "follower"):
        path = out / f"{name}.json"
        figures[name] = json.loads(path.read_text()) if path.exists() else None
    if failed is not None:
        figures["follower"] = {**(figures["follower"] or {"process": {}}), "failed": failed}
    return figures


def run_on_host(scenario_path: Path, out: Path, *, duration: float | None = None,
                deadline_us: int = 800, priority: int | None = 70,
                meas_hold_max: int | None = None, soak: bool = False) -> dict[str, Any]:
    """One real-time run on this host: hil.bench.follower, then hil.bench.drive_timer, two
    processes on a udp_multicast bus of their own (a port no other bench uses); the figures of
    both, as one dict (also out/figures.json)."""
    out.mkdir(parents=True, exist_ok=True)
    group, port = "239.74.163.2", 20000 + random.randrange(20000)
    bus = ["--interface", "udp_multicast", "--channel", group, "--port", str(port),
           "--scenario", str(scenario_path)]
    cpu_drive, cpu_follower = _cpus()

    def pin(cpu: int | None, prio: int | None) -> list[str]:
        return ([] if cpu is None else ["--cpu", str(cpu)]) + \
               ([] if prio is None else ["--priority", str(prio)])

    follower_argv = [sys.executable, "-m", "hil.bench.follower", *bus,
                     "--deadline-us", str(deadline_us), "--report", str(out / "follower.json"),
                     "--record", str(out / "record.npz"), *pin(cpu_follower, priority)]
    if duration is not None:
        follower_argv += ["--duration", str(duration)]
    if soak and duration is not None:
        # the paper task, then its force held at rest (going round the circle would wind the
        # joints past the wire's range); timing figures for the whole soak, even after a fault
        follower_argv += ["--rest-after", "1.5", "--linger-cycles", str(int(duration * 1000))]
    drive_argv = [sys.executable, "-m", "hil.bench.drive_timer", *bus,
                  "--deadline-us", str(deadline_us), "--stats", str(out / "drive.json"),
                  *pin(cpu_drive, None if priority is None else priority + 10)]
    if meas_hold_max is not None:
        drive_argv += ["--meas-hold-max", str(meas_hold_max)]
    figures = {"transport": f"python-can udp_multicast {group}:{port}",
               "drive_process": "hil.bench.drive_timer (the firmware library on its own timer)",
               "deadline_us": deadline_us, "meas_hold_max": meas_hold_max,
               **run_pair(follower_argv, drive_argv, out, timeout_s=(duration or 10.0) + 120.0)}
    (out / "figures.json").write_text(json.dumps(figures, indent=2) + "\n")
    return figures


def describe(title: str, figures: dict[str, Any]) -> str:
    """The figures of one run, as lines for a person."""
    d, f = figures["drive"] or {}, figures["follower"] or {}
    hold = figures["meas_hold_max"]
    lines = [f"{title} ({figures['transport']}; deadline {figures['deadline_us']} us, missing "
             f"measurements bridged for {'the default' if hold is None else hold} cycles)"]
    if d:
        proc = d.get("process", {}).get("scheduler", figures.get("drive_scheduling", "?"))
        running = (f" ({d['running_deadline_misses']} of {d['running_cycles']} while RUNNING)"
                   if "running_cycles" in d else "")
        lines.append(f"  drive ({figures.get('drive_process', 'cycle master')}; {proc}): "
                     f"{d['cycles']} cycles, deadline misses {d['deadline_misses']}{running}, "
                     f"late wake-ups {d['late_wakeups']}, max wake-up lateness "
                     f"{d['max_wake_late_us']} us")
        which = "running_sync_to_torque_us" if "running_sync_to_torque_us" in d \
            else "sync_to_torque_us"
        s = d[which]
        lines.append(f"  drive SYNC-to-torque{' while RUNNING' if 'running' in which else ''}: "
                     f"p50 {s['p50']} us, p99 {s['p99']} us, max {s['max']} us; final state "
                     f"{DRIVE_STATES.get(d['final_state'], d['final_state'])}, fault bits "
                     f"{d['fault_bits']}")
    if f:
        p = f["process"]
        if p:
            lines.append(f"  follower ({p['scheduler']}; memory {p['memory']}; CPUs "
                         f"{p['cpus']}; gc {p['gc']})")
        if "failed" in f:
            lines.append(f"  follower failed: {f['failed']}")
        if "answer_latency_us" in f:
            a, t = f["answer_latency_us"], f["sync_to_torque_us"]
            lines.append(f"  follower SYNC-to-answer: p50 {a['p50']} us, p99 {a['p99']} us, max "
                         f"{a['max']} us over {a['n']} SYNCs; answers after the deadline "
                         f"{f['late_answers']}, SYNCs let go {f['stale_syncs']}, torques "
                         f"missing {f['torques_missing']}")
            w = f["wake_latency_us"]
            lines.append(f"  of which SYNC to the loop (kernel wake-up, python-can recv, E2E check): "
                         f"p50 {w['p50']} us, p99 {w['p99']} us, max {w['max']} us")
            lines.append(f"  SYNC-to-torque seen by the follower: p50 {t['p50']} us, p99 "
                         f"{t['p99']} us, max {t['max']} us; plant lag max "
                         f"{f['plant_lag_max_s'] * 1e6:.0f} us, catch-up steps "
                         f"{f['catch_up_steps']}, record rows held {f.get('held_rows', 0)}; tracked objects +{f['tracked_objects_growth']},"
                         f" max RSS +{f['maxrss_growth_kib']} KiB in the loop")
            lines.append(f"  run: {f['stop_reason']}, {f['cycles_recorded']} cycles recorded")
            m = f.get("metrics")
            if m:
                bad = bound_violations(m)
                lines.append(
                    f"  metrics: force rms {m['force']['rms_error_N']:.3f} N, overshoot "
                    f"{m['force']['step_overshoot_pct']:.1f} %, settles "
                    f"{m['force']['settle_samples']}; velocity rms "
                    f"{m['velocity']['rms_error_mps']:.4f} m/s, overshoot "
                    f"{m['velocity']['step_overshoot_pct']:.1f} %, settles "
                    f"{m['velocity']['settle_samples']}; contact lost {m['contact_lost_s']} s; "
                    f"bus load {m['bus']['load_pct']:.1f} %; E2E errors {m['bus']['e2e_errors']}")
                lines.append("  within the bounds of issue 3: " +
                             ("yes" if not bad else "NO: " + "; ".join(bad)))
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m hil.bench.realtime",
                                 description="The paper task and a soak in real time on this "
                                 "host: the drive on its own 1 kHz timer and the follower, two "
                                 "processes on a python-can udp_multicast bus.")
    ap.add_argument("--scenario", type=Path, default=DEFAULT_SCENARIO)
    ap.add_argument("--out", type=Path, default=Path("out/realtime"))
    ap.add_argument("--soak-s", type=float, default=60.0, help="soak duration (0: none)")
    ap.add_argument("--deadline-us", type=int, default=800)
    ap.add_argument("--meas-hold-max", type=int, default=10,
                    help="cycles the drive bridges missing measurements (the drive's default "
                    "is 3; 10, the table's maximum, rides out a stall of the host)")
    ap.add_argument("--no-rt", action="store_true", help="do not ask for SCHED_FIFO")
    args = ap.parse_args(argv)
    prio = None if args.no_rt else 70
    print("Real time on this host: figures of this machine at this moment, printed, never "
          "asserted (other work on the machine shows in them)", flush=True)
    runs = [("paper task (1.5 s)", None, "paper")]
    if args.soak_s > 0:
        runs.append((f"soak ({args.soak_s:g} s: the paper task, then 20 N held at rest)",
                     args.soak_s, "soak"))
    for title, duration, sub in runs:
        figures = run_on_host(args.scenario, args.out / sub, duration=duration,
                              deadline_us=args.deadline_us, priority=prio,
                              meas_hold_max=args.meas_hold_max, soak=sub == "soak")
        print(describe(title, figures), flush=True)
    print(f"Figures in {args.out}/*/figures.json")
    return 0


if __name__ == "__main__":
    sys.exit(main())
