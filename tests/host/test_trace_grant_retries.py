"""A host descheduled between a trace PREPARE and its TRACE_CONFIG (a joint cycle of the drive
falls between the two frames, so the one-cycle grant lapses) tries again, and a busy machine
that splits the pair several times in a row still gets its trace set up (seen on a loaded CI
VM: three splits in a row failed the console's `trace setup`)."""
from __future__ import annotations

import can
import pytest

import drivecore
from hil.bench.firmware_config import RunVariant, firmware_config
from hil.bench.in_process_drive import InProcessDrive
from hil.scenario import load_scenario
from host.drive_client import GRANT_ATTEMPTS, DriveClient, DriveError
from protocol.codec import Protocol, load_database

from .drive_link import DriveLink

CONFIG_ID = load_database().get_message_by_name("TRACE_CONFIG").frame_id


class SplittingDrive:
    """The in-process drive with a SYNC (a joint cycle) slipped in before the first `splits`
    TRACE_CONFIG frames, as a descheduled host would cause."""

    def __init__(self, splits: int) -> None:
        fw = drivecore.load("f32")
        self.drive = InProcessDrive(None, firmware_config(fw, load_scenario(), RunVariant("deadbeat")), fw)
        self.splits = splits
        self.cycle = 0
        self.sync = Protocol().encoder("SYNC")

    def handle(self, msg: can.Message) -> list[can.Message]:
        out: list[can.Message] = []
        if msg.arbitration_id == CONFIG_ID and self.splits > 0:
            self.splits -= 1
            self.cycle += 1
            out += self.drive.handle(self.sync(self.cycle))
        return out + self.drive.handle(msg)


@pytest.mark.parametrize("splits", [1, 3, GRANT_ATTEMPTS - 1])
def test_a_split_grant_is_tried_again(splits):
    node = SplittingDrive(splits)
    client = DriveClient(DriveLink(node.handle), timeout=0.5, retries=1)
    try:
        client.trace_configure(["force_normal", "force_desired"])
        assert node.splits == 0, "the test did not split the grant"
    finally:
        client.close()
        client.bus.shutdown()


def test_a_grant_that_never_holds_is_refused_in_words():
    node = SplittingDrive(10 * GRANT_ATTEMPTS)
    client = DriveClient(DriveLink(node.handle), timeout=0.5, retries=1)
    try:
        with pytest.raises(DriveError, match="refused"):
            client.trace_configure(["force_normal"])
    finally:
        client.close()
        client.bus.shutdown()
