"""The HIL bench as a free-running CAN node: the emulated arm, force sensor and contact, and
the cycle master, on any python-can bus, for people and tools that play the host themselves
(the tuning console; a real host program).

Unlike hil.bench.lockstep.Bench (which also plays the host and runs one scripted task in simulated
time), the node runs until stopped and sends only what the plant side sends: per joint cycle
k the joint measurements (and in task cycles the force reading), then SYNC(k); it waits for
TORQUE_CMD(k) and integrates one joint period with it. It is paced: never faster than
`speed` x real time, slower when the machine cannot keep up (every cycle still waits for its
torque, so the results do not depend on the pace). Set-points and commands come from the host.
With `host_paced` the node also waits, before each task cycle k of a run, for the host's
TASK_SETPOINT of that task period (one whose `cycle` is in k - joint_ratio + 1 .. k: a host
that answers the drive's clock, as host.task_runner does, sends it half a period ahead): a
paused world for the host too, so what a run measures does not depend on whether the host's
thread ran in time on a loaded machine. It waits only while the drive reports RUNNING and the
host streams set-points: a DRIVE_COMMAND or EMERGENCY_STOP from the host (the DISARM that ends
a run, a stop) ends the wait at once, and a host that sends none within setpoint_timeout_s
(default: reply_timeout_s) is no longer waited for until it sends one again (NodeStats.host_late
counts those task cycles).

The emulated brakes hold the arm unless the drive reports RUNNING. When the drive drops back
to IDLE after a run, the bench puts the arm back at the task's start pose (an operator
re-homing the arm), so the next run starts where the task file says.

    python -m hil.bench.plant_node --interface socketcan --channel vcan0 [--scenario FILE]
"""
from __future__ import annotations

import argparse
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

import can

from protocol.codec import FrameRejected, Protocol, ProtocolError

from hil.bench.lockstep import RUNNING, SYNC_MODULUS
from hil.plant.contact_plant import ContactPlant
from hil.scenario import DEFAULT_SCENARIO, Scenario, load_scenario_for

IDLE = 0


@dataclass
class NodeStats:
    cycles: int = 0
    lost_torques: int = 0
    runs: int = 0                 # times the drive went RUNNING
    e2e_rejects: int = 0
    host_late: int = 0            # host_paced: task cycles that went on without a set-point
    sim_time_s: float = 0.0
    wall_time_s: float = 0.0
    drive_state: int = -1
    history: list[str] = field(default_factory=list)

    @property
    def real_time_factor(self) -> float:
        return self.sim_time_s / self.wall_time_s if self.wall_time_s > 0 else 0.0


class PlantNode:
    """The plant side of the bus, in its own thread (start/stop) or in the caller's (run)."""

    def __init__(self, scenario: Scenario, bus: can.BusABC, *, speed: float = 1.0,
                 reply_timeout_s: float = 0.05, host_paced: bool = False,
                 setpoint_timeout_s: float | None = None) -> None:
        if not speed > 0:
            raise ValueError("speed must be > 0 (1.0 = real time)")
        self.scenario = scenario
        self.bus = bus
        self.speed = speed
        self.reply_timeout_s = reply_timeout_s
        self.proto = Protocol()
        self._torque_id = self.proto.message("TORQUE_CMD").frame_id
        setpoint = self.proto.layout("TASK_SETPOINT")
        self._setpoint_id = setpoint.frame_id
        self._setpoint_length = self.proto.message("TASK_SETPOINT").length
        self._setpoint_unpack = setpoint.unpack
        self._setpoint_cycle_at = setpoint.index["cycle"]
        self._command_ids = {self.proto.message(n).frame_id
                             for n in ("DRIVE_COMMAND", "EMERGENCY_STOP")}
        self.host_paced = host_paced
        self.setpoint_timeout_s = (reply_timeout_s if setpoint_timeout_s is None
                                   else setpoint_timeout_s)
        self._setpoint_cycle: int | None = None   # `cycle` of the last TASK_SETPOINT heard
        self._host_streaming = False  # set-points come during this run: wait for each period's
        self._host_ended_run = False  # a host command since the drive went RUNNING
        self.tj = scenario.controller.joint_period
        self.ratio = scenario.controller.joint_ratio
        self.plant = ContactPlant.from_scenario(scenario)
        self.stats = NodeStats()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._was_running = False

    # ------------------------------------------------------------------ life
    def start(self) -> PlantNode:
        self._thread = threading.Thread(target=self.run, name="plant-node", daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5.0)

    def rehome(self) -> None:
        """Back to the task's start pose, at rest, in contact."""
        self.plant = ContactPlant.from_scenario(self.scenario)

    # ------------------------------------------------------------------ loop
    def _send(self, name: str, signals: dict[str, float]) -> None:
        self.bus.send(self.proto.encode(name, signals))

    def _await_torque(self, cycle: int) -> dict[str, float] | None:
        deadline = time.monotonic() + self.reply_timeout_s
        while (msg := self._next_frame(deadline)) is not None:
            if msg.arbitration_id != self._torque_id:
                continue  # the host's and the drive's other frames are not the plant's business
            try:
                rx = self.proto.decode(msg)
            except FrameRejected:
                self.stats.e2e_rejects += 1
                continue
            except ProtocolError:
                continue
            if int(rx.signals["cycle"]) == cycle:
                return rx.signals
        return None

    def _next_frame(self, deadline: float) -> can.Message | None:
        """The next frame before `deadline` (None when time is up), noting a host set-point."""
        remaining = deadline - time.monotonic()
        msg = self.bus.recv(timeout=remaining) if remaining > 0 else None
        if msg is None:
            return None
        if (msg.arbitration_id == self._setpoint_id
                and len(msg.data) == self._setpoint_length):
            # its cycle only (no E2E check: the plant paces on it, the drive judges it)
            self._setpoint_cycle = int(self._setpoint_unpack(bytes(msg.data))[
                self._setpoint_cycle_at])
            self._host_streaming = (self.stats.drive_state == RUNNING
                                    and not self._host_ended_run)
        elif msg.arbitration_id in self._command_ids:
            # the host ends the run (DISARM) or stops the drive: a set-point still in flight
            # must not make the node wait again before the drive's answer shows it
            self._host_ended_run, self._host_streaming = True, False
        return msg

    def _has_setpoint_for(self, cycle: int) -> bool:
        """A set-point of the task period that task cycle `cycle` opens has been heard."""
        n = self._setpoint_cycle
        return n is not None and (cycle - n) % SYNC_MODULUS < self.ratio

    def _await_setpoint(self, cycle: int) -> None:
        """host_paced: the host's set-point for task cycle `cycle` before it runs, while the
        drive is RUNNING and the host streams set-points; see the module's docstring."""
        if not (self._host_streaming and self.stats.drive_state == RUNNING):
            return
        deadline = time.monotonic() + self.setpoint_timeout_s
        while (self._host_streaming and not self._has_setpoint_for(cycle)
               and self._next_frame(deadline) is not None):
            pass
        if self._host_streaming and not self._has_setpoint_for(cycle):
            self.stats.host_late += 1
            self._host_streaming = False   # until the host sends one again

    def run(self) -> None:
        wall0 = start = time.monotonic()
        k = 0
        while not self._stop.is_set():
            cycle = k % SYNC_MODULUS
            self.proto.open_cycle(cycle)   # the frames of this cycle carry it (cycle-bound)
            m = self.plant.measure()
            if cycle % self.ratio == 0:
                if self.host_paced:
                    self._await_setpoint(cycle)
                self._send("FORCE_MEAS", {"fx": float(m.force[0]), "fy": float(m.force[1])})
            self._send("JOINT1_MEAS", {"position": float(m.q[0]), "velocity": float(m.qdot[0])})
            self._send("JOINT2_MEAS", {"position": float(m.q[1]), "velocity": float(m.qdot[1])})
            self._send("SYNC", {"cycle": cycle})
            reply = self._await_torque(cycle)
            state = int(reply["drive_state"]) if reply is not None else -1
            if reply is None:
                self.stats.lost_torques += 1
            self._track_state(state)
            if state == RUNNING:
                try:
                    self.plant.step([reply["tau1"], reply["tau2"]], self.tj)
                except ValueError:
                    pass  # a torque the plant refuses is not applied: brakes stay on
            k += 1
            self.stats.cycles = k
            self.stats.sim_time_s = k * self.tj
            # pace: cycle k+1 may not start before (k+1) tj / speed of wall time
            ahead = wall0 + k * self.tj / self.speed - time.monotonic()
            if ahead > 0:
                time.sleep(ahead)
            elif ahead < -0.02:
                wall0 -= ahead   # behind: carry on from now, never race to catch up
            self.stats.wall_time_s = time.monotonic() - start

    def _track_state(self, state: int) -> None:
        if state != self.stats.drive_state:
            self.stats.history.append(f"{self.stats.sim_time_s:.3f}s: {state}")
            del self.stats.history[:-20]
        if state == RUNNING and not self._was_running:
            self.stats.runs += 1
            self._was_running = True
            self._host_ended_run = False
        elif state == IDLE and self._was_running:
            self._was_running = False
            self.rehome()
        elif state not in (RUNNING, -1):
            # brakes on; after a fault or stop the arm stays where it is until IDLE
            pass
        self.stats.drive_state = state


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description="The HIL bench's plant as a CAN node "
                                     "(cycle master; the host sends set-points and commands).")
    parser.add_argument("--interface", default="socketcan", help="python-can interface")
    parser.add_argument("--channel", default="vcan0")
    parser.add_argument("--scenario", type=Path, default=DEFAULT_SCENARIO)
    parser.add_argument("--speed", type=float, default=1.0,
                        help="at most this many times real time (default 1.0)")
    parser.add_argument("--reply-timeout", type=float, default=0.05,
                        help="seconds to wait for each TORQUE_CMD")
    parser.add_argument("--host-paced", action="store_true",
                        help="during a run, wait before each task cycle for the host's "
                             "set-point of its period (a late host pauses the world)")
    parser.add_argument("--setpoint-timeout", type=float, default=None,
                        help="with --host-paced: seconds to wait for a set-point before the "
                             "host counts as gone (default: --reply-timeout)")
    args = parser.parse_args(argv)
    try:
        bus = can.Bus(interface=args.interface, channel=args.channel)
    except (can.CanError, OSError, ValueError) as e:
        print(f"bench_node: cannot open {args.interface} {args.channel}: {e}", file=sys.stderr)
        return 2
    node = PlantNode(load_scenario_for("python -m hil.bench.plant_node", args.scenario), bus, speed=args.speed,
                     reply_timeout_s=args.reply_timeout, host_paced=args.host_paced,
                     setpoint_timeout_s=args.setpoint_timeout)
    print(f"bench_node: plant on {args.interface} {args.channel}, joint period "
          f"{node.tj * 1e3:.1f} ms, at most {args.speed:g}x real time"
          + (", host-paced" if args.host_paced else ""), file=sys.stderr, flush=True)
    try:
        node.run()
    except KeyboardInterrupt:
        pass
    finally:
        bus.shutdown()
        s = node.stats
        print(f"bench_node: {s.cycles} cycles, {s.lost_torques} torques lost, {s.runs} runs, "
              f"real-time factor {s.real_time_factor:.2f}"
              + (f", {s.host_late} task cycles without the host's set-point"
                 if args.host_paced else ""), file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
