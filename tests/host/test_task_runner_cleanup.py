"""A task run that cannot reach the drive leaves nothing behind: its frame listener is removed
even when the final DISARM gets no answer (it used to stay attached for the session, sending
set-points on every TORQUE_CMD and keeping every frame)."""
from __future__ import annotations

import can

from hil.scenario import DEFAULT_SCENARIO
from host.drive_client import DriveClient, DriveError
from host.task_runner import TaskRunner


def test_a_run_against_no_drive_removes_its_listener() -> None:
    with can.Bus(interface="virtual", channel="task-runner-cleanup") as bus:
        client = DriveClient(bus, timeout=0.05, retries=0)
        try:
            runner = TaskRunner(client, DEFAULT_SCENARIO)
            try:
                runner.run()
            except DriveError:
                pass            # nobody answers: an error, but a clean one
            assert client._listeners == []
        finally:
            client.close()
