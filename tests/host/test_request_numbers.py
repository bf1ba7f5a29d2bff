"""The client's request numbers against the real firmware (in-process, frame by frame): what
the drive accepts, a restarted client resuming after the drive's last number, and a lost
answer recovered by a resend with a new number."""
from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import can
import pytest

import drivecore
from hil.bench.firmware_config import RunVariant, firmware_config
from hil.bench.in_process_drive import InProcessDrive
from hil.scenario import load_scenario
from host.drive_client import DriveClient
from host.parameters import by_name

from .drive_link import DriveLink


@pytest.fixture
def drive() -> InProcessDrive:
    fw = drivecore.load("f32")
    return InProcessDrive(None, firmware_config(fw, load_scenario(), RunVariant("deadbeat")), fw)


def _client(node: Any) -> DriveClient:
    return DriveClient(DriveLink(node), timeout=0.5, retries=1)


@pytest.fixture
def clients() -> Iterator[list[DriveClient]]:
    made: list[DriveClient] = []
    yield made
    for c in made:
        c.close()
        c.bus.shutdown()


def test_a_restarted_client_resumes_after_the_drives_numbers(drive, clients) -> None:
    lib, d = drive.fw.lib, drive.drive
    first = _client(drive.handle)
    clients.append(first)
    rho1 = by_name("rho1")
    for v in (60.0, 61.0, 62.0):
        first.write(rho1, v)
    first.estop()
    first.command("CLEAR_FAULT")
    assert int(d.state) == lib.HDC_DRIVE_IDLE
    first.trace_configure(["force_normal"])
    # a new console on the same drive starts its numbering at 0: the drive answers STALE with
    # its last number, or the client reads it (drive_command_number, trace_read_number)
    second = _client(drive.handle)
    clients.append(second)
    assert second.write(rho1, 70.0) == 70.0
    assert float(d.cfg.sliding.rho[0]) == 70.0
    second.estop()
    second.command("CLEAR_FAULT")
    assert int(d.state) == lib.HDC_DRIVE_IDLE
    second.trace_configure(["force_normal", "force_desired"])
    assert int(d.trace.channels) == 2
    # and the first one, now behind, resumes in turn
    assert first.write(rho1, 75.0) == 75.0


def test_a_lost_answer_is_recovered_with_a_new_number(drive, clients) -> None:
    dropped: list[can.Message] = []

    def lossy(msg: can.Message) -> list[can.Message]:
        out = drive.handle(msg)
        if not dropped and out:
            dropped.extend(out)          # the drive acted; its answer is lost on the way
            return []
        return out

    client = _client(lossy)
    clients.append(client)
    rho1 = by_name("rho1")
    assert client.write(rho1, 90.0) == 90.0               # the resend, with the next number
    assert len(dropped) == 1
    assert client.read(rho1) == 90.0
