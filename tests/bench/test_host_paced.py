"""A host-paced bench (PlantNode host_paced, the loopback's default) waits during a run for each
task period's set-point, so a host that is late (a console on a busy desktop, or in a loaded
VM) pauses the emulated world instead of handing the drive its step a task period late: the
dead-beat counts of the paper's task hold however late the host is, and the run's end (the
host's DISARM, after which no set-point comes) does not stall the bench."""
from __future__ import annotations

import queue
import threading
import time

import can
import pytest

from hil.bench.loopback import LoopbackBench
from hil.scenario import DEFAULT_SCENARIO
from host.bus_log import decode_messages
from host.drive_client import DriveClient
from host.run_summary import summarize
from host.task_runner import TaskRunner
from protocol.dbc import load_database

SETPOINT_ID = load_database().get_message_by_name("TASK_SETPOINT").frame_id
LATE_S = 0.04    # four task periods of real time


class LateSetpoints:
    """The host's TASK_SETPOINT frames reach the bus LATE_S after it sends them, in order."""

    def __init__(self, bus: can.BusABC) -> None:
        self._send = bus.send
        self._due: queue.Queue[tuple[float, can.Message] | None] = queue.Queue()
        self._thread = threading.Thread(target=self._deliver, daemon=True)
        self._thread.start()
        bus.send = self.send  # type: ignore[method-assign]

    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        if msg.arbitration_id == SETPOINT_ID:
            self._due.put((time.monotonic() + LATE_S, msg))
        else:
            self._send(msg, timeout)

    def _deliver(self) -> None:
        while (item := self._due.get()) is not None:
            due, msg = item
            time.sleep(max(0.0, due - time.monotonic()))
            self._send(msg)

    def close(self) -> None:
        self._due.put(None)
        self._thread.join(timeout=5.0)


@pytest.fixture
def late_host_run():
    bench = LoopbackBench().start()
    bus = bench.connect()
    late = LateSetpoints(bus)
    client = DriveClient(bus, timeout=2.0)
    try:
        client.wait_status(10.0)
        runner = TaskRunner(client, DEFAULT_SCENARIO)
        runner.configure()
        yield bench, client, runner, runner.run()
    finally:
        client.close()
        late.close()
        bench.stop()


def test_a_late_host_leaves_the_dead_beat_counts_of_the_paper_task(late_host_run) -> None:
    bench, _, runner, result = late_host_run
    assert result.completed, result.stop_reason
    c = runner.scenario.controller
    log = decode_messages(result.messages, source="late host",
                          joint_period_s=c.joint_period).task_run(c.ts)
    s = summarize(log, surface=runner.scenario.surface)
    force_step = next(g for g in s.segments if g.force_step)
    velocity_step = next(g for g in s.segments if g.velocity_step)
    # dead-beat (section 4): the force step settles in 3 task samples, the speed step in 2
    assert force_step.force_settle_samples == 3, force_step
    assert velocity_step.velocity_settle_samples == 2, velocity_step
    assert s.faults_seen == ()
    assert bench.node is not None and bench.node.stats.host_late == 0


def test_the_end_of_a_run_does_not_hold_the_bench(late_host_run) -> None:
    """After the run's DISARM no set-point comes: the node must go on at once, not wait out
    its reply time-out for one (which counts a late host)."""
    bench, client, _, result = late_host_run
    assert result.completed, result.stop_reason
    node = bench.node
    assert node is not None
    cycles = node.stats.cycles
    deadline = time.monotonic() + 120.0        # a hang guard only: the count decides
    while node.stats.cycles < cycles + 50 and time.monotonic() < deadline:
        time.sleep(0.01)
    assert node.stats.cycles >= cycles + 50
    assert node.stats.host_late == 0
    assert client.state() == "IDLE"
