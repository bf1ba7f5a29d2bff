"""Issue 12 item 6: the client takes for a request only the answer that names it.

The drive here is scripted so that an answer to an earlier request arrives late, just before
the answer to the current one (a slow drive, a resend whose first answer was only delayed).
The old client took any PARAM_RESPONSE for SAVE and RESTORE_DEFAULTS and matched READ/WRITE on
param_id only: a late READ answer (OK, 100) passed for the SAVE's "store #100" while the drive
said STORAGE_ERROR. Every PARAM_RESPONSE now names its request (number and op), so the late
one is ignored. The answers are filled from the DBC at hand, so this also runs on the old
protocol, where it fails."""
from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import can
import pytest

from host.drive_client import DriveClient, ParamRefused
from host.parameters import by_name
from protocol.codec import Protocol

from .drive_link import DriveLink

STORAGE_ERROR = 5


class LateDrive:
    """Answers every PARAM_REQUEST; holds back the answer to each READ and sends it just before
    the answer to the next request, as a late answer."""

    def __init__(self) -> None:
        self.proto = Protocol()            # the drive's end: decodes requests, encodes answers
        self.late: can.Message | None = None
        self.values: dict[int, float] = {}
        self.save_status = STORAGE_ERROR

    def _answer(self, request: Any, status: int, value: float) -> can.Message:
        layout = [s.name for s in self.proto.message("PARAM_RESPONSE").signals
                  if s.name not in ("crc", "counter")]
        given = {"status": status, "value": value,
                 "param_id": int(request.signals["param_id"]),
                 "op": int(request.signals["op"]),
                 # the request number: sequence * 16 + counter
                 "request": (int(request.signals.get("sequence", 0)) << 4 | request.counter)
                 & ((1 << self.proto.message("PARAM_RESPONSE")
                       .get_signal_by_name("request").length) - 1)}
        return self.proto.encode("PARAM_RESPONSE", {n: given[n] for n in layout})

    def __call__(self, msg: can.Message) -> list[can.Message]:
        if msg.arbitration_id != self.proto.message("PARAM_REQUEST").frame_id:
            return []
        rx = self.proto.decode(msg)
        op, pid = int(rx.signals["op"]), int(rx.signals["param_id"])
        out = [self.late] if self.late is not None else []
        self.late = None
        if op == 0:                                           # READ: its answer comes late
            self.late = self._answer(rx, 0, self.values.get(pid, 100.0))
        elif op == 1:                                         # WRITE
            self.values[pid] = float(rx.signals["value"])
            out.append(self._answer(rx, 0, self.values[pid]))
        elif op == 2:                                         # SAVE: the store fails
            out.append(self._answer(rx, self.save_status, 3.0))
        else:
            out.append(self._answer(rx, 0, 0.0))
        return out


@pytest.fixture
def late() -> Iterator[tuple[DriveClient, LateDrive]]:
    node = LateDrive()
    client = DriveClient(DriveLink(node), timeout=0.3, retries=0)
    try:
        yield client, node
    finally:
        client.close()
        client.bus.shutdown()


def _read_with_late_answer(client: DriveClient, name: str) -> None:
    """A READ whose answer does not come in time (it comes with the next answer)."""
    try:
        client.read(by_name(name))
    except Exception:  # noqa: BLE001 - only the late answer it leaves behind matters here
        pass


def test_a_late_read_answer_is_not_taken_for_the_failed_save(late) -> None:
    client, node = late
    _read_with_late_answer(client, "store_sequence")     # answer: OK, 100 -- but late
    with pytest.raises(ParamRefused) as refused:
        stored = client.save()
        pytest.fail(f"save() reported success (store #{stored}) while the drive said "
                    "STORAGE_ERROR")
    assert refused.value.status == "STORAGE_ERROR"


def test_a_late_read_answer_of_the_same_parameter_is_not_taken_for_a_write(late) -> None:
    client, node = late
    rho1 = by_name("rho1")
    node.values[rho1.id] = 50.0
    _read_with_late_answer(client, "rho1")               # answer: OK, 50 -- but late
    assert client.write(rho1, 80.0) == 80.0              # not the old 50 of the READ
