"""The synchronous in-process bus (hil.bench.sync_bus): the lockstep loopback's wire changes
nothing but the cost. The same paper run over python-can's threaded virtual bus and over the
synchronous bus gives the same records and the same frames, byte for byte."""
from __future__ import annotations

import can
import numpy as np

from hil.bench.sync_bus import SynchronousBus
from hil.experiments.paper import VARIANTS, run_loopback, run_on_virtual_bus
from hil.scenario import load_scenario


class Echo:
    """A node that answers each frame with two: its id + 1 and + 2."""

    def __init__(self) -> None:
        self.seen: list[can.Message] = []

    def handle(self, msg: can.Message) -> list[can.Message]:
        self.seen.append(msg)
        return [can.Message(arbitration_id=msg.arbitration_id + k, is_extended_id=False,
                            data=bytes(msg.data)) for k in (1, 2)]


def test_frames_reach_the_node_at_once_and_answers_come_back_in_order() -> None:
    node = Echo()
    with SynchronousBus(node) as bus:
        sent = can.Message(arbitration_id=0x100, is_extended_id=False, data=b"\x01\x02")
        bus.send(sent)
        assert node.seen == [sent]                  # handed over inside send()
        got = [bus.recv(timeout=5.0), bus.recv(timeout=5.0)]
        assert [m.arbitration_id for m in got] == [0x101, 0x102]
        assert bus.recv(timeout=5.0) is None        # nothing else can ever come
        assert bus.pending == 0


def test_receive_filters_apply() -> None:
    with SynchronousBus(Echo(), can_filters=[{"can_id": 0x102, "can_mask": 0x7FF}]) as bus:
        bus.send(can.Message(arbitration_id=0x100, is_extended_id=False, data=b""))
        assert bus.recv().arbitration_id == 0x102
        assert bus.recv() is None


def _frames(rec):
    return [(f.direction, f.timestamp, f.msg.arbitration_id, bytes(f.msg.data)) for f in rec.frames]


def test_the_paper_run_is_the_same_on_the_virtual_bus_and_the_synchronous_bus() -> None:
    sc = load_scenario()
    fast = run_loopback(sc, VARIANTS[0])
    slow = run_on_virtual_bus(sc)
    assert fast.stop_reason == slow.stop_reason == "completed"
    for name, a in slow.arrays().items():
        assert np.array_equal(a, fast.arrays()[name]), name
    assert _frames(fast) == _frames(slow)
