"""Review: a stale DRIVE_COMMAND is dropped without an answer; a client whose numbering fell
behind by more than 16 never learns it, so every later command of it (DISARM, CLEAR_FAULT) is
silently ignored."""
from .test_request_numbers import _client, clients, drive  # noqa: F401


def test_behind_client_commands_ignored(drive, clients):
    lib, d = drive.fw.lib, drive.drive
    first = _client(drive.handle); clients.append(first)
    first.estop(); first.command("CLEAR_FAULT")
    assert int(d.state) == lib.HDC_DRIVE_IDLE
    second = _client(drive.handle); clients.append(second)
    for _ in range(10):
        second.estop(); second.command("CLEAR_FAULT")
    first.estop()
    first.command("CLEAR_FAULT")
    print("state", int(d.state), "last", d.rx[lib.HDC_RX_DRIVE_COMMAND].last_request)
    assert int(d.state) == lib.HDC_DRIVE_IDLE, "CLEAR_FAULT of the first console silently ignored"


def test_a_lost_command_is_sent_once_more(drive, clients):
    """The drive answers no command: the client checks drive_command_number after it and
    resends once when the drive did not take it (here: lost on the way)."""
    lib, d = drive.fw.lib, drive.drive
    command_id = 0x020
    dropped = []

    def lossy(msg):
        if msg.arbitration_id == command_id and len(dropped) == 1:
            dropped.append(msg)            # the second command frame never arrives
            return []
        if msg.arbitration_id == command_id:
            dropped.append(None)
        return drive.handle(msg)

    client = _client(lossy); clients.append(client)
    client.estop(); client.command("CLEAR_FAULT")
    assert int(d.state) == lib.HDC_DRIVE_IDLE
    client.estop()
    client.command("CLEAR_FAULT")          # lost, then resent after the check
    assert int(d.state) == lib.HDC_DRIVE_IDLE
    assert len(dropped) == 3
