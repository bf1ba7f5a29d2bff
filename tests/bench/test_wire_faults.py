"""The wire-impairment layer (hil.bench.wire_faults): each fault kind does to the frames what
it says, on a small synthetic traffic against a recording node; with all rates 0 the paper run
is bit-identical to a run without the layer; a seed gives the same impairments every time; and
the drive detects what the wire does and never acts on a corrupted frame."""
from __future__ import annotations

from collections.abc import Callable

import can
import numpy as np
import pytest

import drivecore
from protocol.codec import RUNNING, E2EStatus, FrameRejected, Protocol
from protocol.e2e import check_profile2_crc, cycle_fold, profile2_crc

from hil.bench.firmware_config import firmware_config
from hil.bench.in_process_drive import InProcessDrive
from hil.bench.lockstep import Bench
from hil.bench.sync_bus import SynchronousBus
from hil.bench.wire_faults import (FAULT_KINDS, FaultRate, WireFaultBus, WireFaults,
                                   fault_names, last_drive_status, run_loopback_with_faults)
from hil.experiments.metrics import run_metrics
from hil.experiments.paper import VARIANTS, run_loopback
from hil.scenario import load_scenario

PROTO = Protocol()
ID = {name: PROTO.layout(name).frame_id for name in
      ("SYNC", "JOINT1_MEAS", "JOINT2_MEAS", "FORCE_MEAS", "TASK_SETPOINT", "TORQUE_CMD")}
NAME = {v: k for k, v in ID.items()}
J1_IDS = PROTO.sender("JOINT1_MEAS").config.data_ids
# the synthetic traffic writes its cycle number into every frame: signal, scale
ORIGIN = {"SYNC": ("cycle", 1), "JOINT1_MEAS": ("position", 1e-3),
          "JOINT2_MEAS": ("position", 1e-3), "FORCE_MEAS": ("fx", 0.1),
          "TASK_SETPOINT": ("f_d", 0.1), "TORQUE_CMD": ("cycle", 1)}
TASK_RATIO = 2


# --------------------------------------------------------------------------- synthetic wire
class Recorder:
    """The drive's end of the wire: keeps a copy of every frame that reached it and answers
    SYNC(k) with TORQUE_CMD(k), RUNNING from cycle `running_from`."""

    def __init__(self, running_from: int = 0) -> None:
        self.proto = Protocol()
        self.running_from = running_from
        self.seen: list[can.Message] = []
        self._torque = self.proto.encoder("TORQUE_CMD")

    def handle(self, msg: can.Message) -> list[can.Message]:
        self.seen.append(can.Message(arbitration_id=msg.arbitration_id, is_extended_id=False,
                                     dlc=msg.dlc, data=bytes(msg.data)))
        if msg.arbitration_id != ID["SYNC"]:
            return []
        k = origin(msg)
        return [self._torque(RUNNING if k >= self.running_from else 1, k, 0.0, 0.0)]


def origin(msg: can.Message) -> int:
    """The cycle a synthetic frame was made in (read without an E2E check)."""
    name = NAME[msg.arbitration_id]
    layout = PROTO.layout(name)
    signal, scale = ORIGIN[name]
    return round(layout.unpack(bytes(msg.data))[layout.index[signal]] / scale)


class Traffic:
    """What the bench sends per cycle k: in task cycles FORCE_MEAS and TASK_SETPOINT, then
    JOINT1/2_MEAS and SYNC(k), each carrying k."""

    def __init__(self) -> None:
        p = Protocol()
        self.force, self.setpoint = p.encoder("FORCE_MEAS"), p.encoder("TASK_SETPOINT")
        self.j1, self.j2, self.sync = (p.encoder("JOINT1_MEAS"), p.encoder("JOINT2_MEAS"),
                                       p.encoder("SYNC"))

    def cycle(self, k: int) -> list[can.Message]:
        out = [self.force(0.1 * k, 0.0), self.setpoint(2, 0.1 * k, 0.0)] \
            if k % TASK_RATIO == 0 else []
        return out + [self.j1(1e-3 * k, 0.0), self.j2(1e-3 * k, 0.0), self.sync(k)]


def run_traffic(faults: WireFaults | dict, cycles: int = 40, running_from: int = 0
                ) -> tuple[WireFaultBus, Recorder, list[can.Message], list[can.Message]]:
    """Send `cycles` cycles through the layer like the bench does (frames, SYNC, read the
    answers): the bus, the node, what the bench sent and what the bench read back."""
    spec = faults if isinstance(faults, WireFaults) else WireFaults.from_dict(faults)
    node, traffic = Recorder(running_from), Traffic()
    sent: list[can.Message] = []
    got: list[can.Message] = []
    with WireFaultBus(SynchronousBus(node), spec) as bus:
        for k in range(cycles):
            for msg in traffic.cycle(k):
                sent.append(msg)
                bus.send(msg)
            while (msg := bus.recv(timeout=0.0)) is not None:
                got.append(msg)
    return bus, node, sent, got


def arrivals(frames: list[can.Message], name: str) -> list[tuple[int, int]]:
    """(cycle the frame was made in, SYNCs that reached the node before it) per `name`."""
    out, syncs = [], 0
    for msg in frames:
        if msg.arbitration_id == ID["SYNC"]:
            syncs += 1
        if msg.arbitration_id == ID[name]:
            out.append((origin(msg), syncs))
    return out


def wire(frames: list[can.Message]) -> list[tuple[int, bytes]]:
    return [(m.arbitration_id, bytes(m.data)) for m in frames]


# --------------------------------------------------------------------------- each kind
def test_no_faults_pass_every_frame_in_order_in_both_directions() -> None:
    bus, node, sent, got = run_traffic({})
    assert wire(node.seen) == wire(sent)
    assert [origin(m) for m in got] == list(range(40))
    assert bus.report() == {} and bus.events == []


def test_drop_loses_exactly_the_named_frames() -> None:
    bus, node, sent, _ = run_traffic({"drop": {"JOINT1_MEAS": 1.0}, "active_from": "first_frame"})
    assert wire(node.seen) == wire([m for m in sent if m.arbitration_id != ID["JOINT1_MEAS"]])
    assert bus.report() == {"drop": {"JOINT1_MEAS": 40}}


def test_drop_rate_is_the_share_of_frames_lost() -> None:
    bus, node, _, _ = run_traffic({"drop": {"JOINT2_MEAS": 0.25}, "seed": 3,
                                   "active_from": "first_frame"}, cycles=2000)
    lost = 2000 - len(arrivals(node.seen, "JOINT2_MEAS"))
    assert lost == bus.counts[("drop", "JOINT2_MEAS")]
    assert 400 < lost < 600      # binomial(2000, 0.25): mean 500, sd 19


def test_late_frame_reaches_the_drive_right_after_its_sync() -> None:
    bus, node, sent, _ = run_traffic({"late": {"JOINT1_MEAS": 1.0}, "active_from": "first_frame"})
    # made in cycle k, it comes after SYNC(k) and before anything of cycle k + 1
    assert arrivals(node.seen, "JOINT1_MEAS") == [(k, k + 1) for k in range(40)]
    after_sync = [node.seen[i + 1] for i, m in enumerate(node.seen[:-1])
                  if m.arbitration_id == ID["SYNC"]]
    assert all(m.arbitration_id == ID["JOINT1_MEAS"] for m in after_sync)
    assert arrivals(node.seen, "JOINT2_MEAS") == [(k, k) for k in range(40)]
    assert bus.report() == {"late": {"JOINT1_MEAS": 40}}


def test_measurement_delay_sends_old_readings_in_fresh_frames() -> None:
    d = 3
    bus, node, _, _ = run_traffic({"measurement_delay_cycles": d,
                                   "delay_frames": ["JOINT1_MEAS", "FORCE_MEAS"],
                                   "active_from": "first_frame"})
    # the frame sent in cycle k carries the reading of cycle k - d (none in the first d cycles:
    # nothing is sent then); FORCE_MEAS, every second cycle, the latest at least 3 cycles old
    assert arrivals(node.seen, "JOINT1_MEAS") == [(k, k + d) for k in range(40 - d)]
    assert arrivals(node.seen, "FORCE_MEAS") == [(k - 4, k) for k in range(4, 40, 2)]
    assert arrivals(node.seen, "JOINT2_MEAS") == [(k, k) for k in range(40)]
    assert arrivals(node.seen, "TASK_SETPOINT") == [(k, k) for k in range(0, 40, 2)]
    assert bus.report() == {"delay": {"FORCE_MEAS": 20, "JOINT1_MEAS": 40}}
    assert bus.injected() == 0       # a delay is a property of the wire, not a fault
    # the sensor is late, not the frame: a receiver that follows the cycle takes every one
    receiver = Protocol()
    assert all(receiver.decode_values(m).status.usable for m in node.seen)


def test_late_and_delay_add_up() -> None:
    _, node, _, _ = run_traffic({"late": {"JOINT1_MEAS": 1.0}, "measurement_delay_cycles": 2,
                                 "active_from": "first_frame"})
    assert arrivals(node.seen, "JOINT1_MEAS") == [(k, k + 3) for k in range(38)]


def test_duplicate_sends_the_same_frame_twice_in_a_row() -> None:
    bus, node, sent, _ = run_traffic({"duplicate": {"FORCE_MEAS": 1.0},
                                      "active_from": "first_frame"})
    doubled = []
    for m in sent:
        doubled += [m, m] if m.arbitration_id == ID["FORCE_MEAS"] else [m]
    assert wire(node.seen) == wire(doubled)
    assert bus.report() == {"duplicate": {"FORCE_MEAS": 20}}


def test_replay_sends_an_earlier_frame_of_the_id_instead() -> None:
    bus, node, sent, _ = run_traffic({"replay": {"JOINT2_MEAS": 1.0}, "replay_age": 3,
                                   "active_from": "first_frame"})
    # the first three have nothing that old to replay them with: lost; then frame k carries
    # k - 3 (so replay hits the frames drop does, and the drive must do the same with both)
    assert [c for c, _ in arrivals(node.seen, "JOINT2_MEAS")] == [k - 3 for k in range(3, 40)]
    assert bus.report() == {"drop": {"JOINT2_MEAS": 3}, "replay": {"JOINT2_MEAS": 37}}
    # a replay is a genuine earlier frame: its CRC holds, only its counter is old
    seen = [m for m in node.seen if m.arbitration_id == ID["JOINT2_MEAS"]]
    want = [m for m in sent if m.arbitration_id == ID["JOINT2_MEAS"]]
    assert wire(seen) == wire(want[:-3])


def test_corrupt_flips_one_bit_and_the_crc_catches_it() -> None:
    bus, node, sent, _ = run_traffic({"corrupt": {"JOINT1_MEAS": 1.0}, "seed": 5,
                                      "active_from": "first_frame"}, cycles=300)
    want = [m for m in sent if m.arbitration_id == ID["JOINT1_MEAS"]]
    seen = [m for m in node.seen if m.arbitration_id == ID["JOINT1_MEAS"]]
    assert len(seen) == len(want) == 300
    flipped = set()
    receiver = Protocol()
    for k, (a, b) in enumerate(zip(want, seen)):
        diff = int.from_bytes(bytes(a.data), "little") ^ int.from_bytes(bytes(b.data), "little")
        assert bin(diff).count("1") == 1
        flipped.add(diff.bit_length() - 1)
        receiver.open_cycle(k)          # the receiver knows the cycle, as the drive does
        with pytest.raises(FrameRejected) as rejected:
            receiver.decode_values(b)
        # WRONG_CRC, unless the flip happens to give the CRC of this frame 16 cycles earlier
        # (its epoch's): then it is refused as stale (a few bit positions at some epochs)
        stale = check_profile2_crc(bytes(b.data), J1_IDS[b.data[1] & 0x0F] ^ cycle_fold(k - 16))
        assert rejected.value.status == (E2EStatus.WRONG_SEQUENCE if stale else E2EStatus.WRONG_CRC)
    assert len(flipped) > 48       # the flips land all over the 64 bits, CRC byte included
    # the bench's own frames (what it logs) were not flipped in place
    for k, m in enumerate(want):
        fresh = Protocol()
        fresh.open_cycle(k)
        assert fresh.decode_values(m).status == E2EStatus.INITIAL
    assert bus.report() == {"corrupt": {"JOINT1_MEAS": 300}}


def test_reorder_swaps_with_the_next_frame_of_the_cycle_only() -> None:
    bus, node, _, _ = run_traffic({"reorder": {"FORCE_MEAS": 1.0, "JOINT2_MEAS": 1.0},
                                   "active_from": "first_frame"}, cycles=4)
    names = [NAME[m.arbitration_id] for m in node.seen]
    task = ["TASK_SETPOINT", "FORCE_MEAS", "JOINT1_MEAS", "JOINT2_MEAS", "SYNC"]
    other = ["JOINT1_MEAS", "JOINT2_MEAS", "SYNC"]
    # JOINT2_MEAS is followed by SYNC only: it goes before it as it was, and is not counted
    assert names == task + other + task + other
    assert bus.report() == {"reorder": {"FORCE_MEAS": 2}}


def test_sync_is_not_impaired_unless_named() -> None:
    every = {kind: {n: 1.0 / len(FAULT_KINDS) for n in ("JOINT1_MEAS", "JOINT2_MEAS")}
             for kind in FAULT_KINDS}
    _, node, _, _ = run_traffic({**every, "measurement_delay_cycles": 1, "seed": 2,
                                 "active_from": "first_frame"}, cycles=200)
    assert [origin(m) for m in node.seen if m.arbitration_id == ID["SYNC"]] == list(range(200))
    _, node, _, _ = run_traffic({"drop": {"SYNC": 1.0}, "active_from": "first_frame"})
    assert not any(m.arbitration_id == ID["SYNC"] for m in node.seen)


def test_the_drives_frames_are_impaired_on_the_way_back() -> None:
    bus, _, _, got = run_traffic({"late": {"TORQUE_CMD": 1.0}, "active_from": "first_frame"})
    # TORQUE_CMD(k) comes back only after the bench sent SYNC(k + 1): one cycle late
    assert [origin(m) for m in got] == list(range(39))
    bus, _, _, got = run_traffic({"drop": {"TORQUE_CMD": 0.5}, "seed": 1,
                                  "active_from": "first_frame"})
    assert len(got) == 40 - bus.counts[("drop", "TORQUE_CMD")]
    assert [e.cycle for e in bus.events] == sorted(set(range(40)) - {origin(m) for m in got})


def test_faults_start_after_the_drive_first_reports_running() -> None:
    bus, node, sent, _ = run_traffic({"drop": {"JOINT1_MEAS": 1.0}}, running_from=10)
    assert bus.running_cycle == 10
    # cycle 10's frames went out before its TORQUE_CMD said RUNNING: cycle 11 is the first hit
    assert [c for c, _ in arrivals(node.seen, "JOINT1_MEAS")] == list(range(11))
    assert bus.report() == {"drop": {"JOINT1_MEAS": 29}}


# --------------------------------------------------------------------------- determinism
def test_a_seed_hits_the_same_frames_and_another_frame_named_does_not_move_them() -> None:
    one = {"drop": {"FORCE_MEAS": 0.2}, "seed": 11, "active_from": "first_frame"}
    a, _, _, _ = run_traffic(one, cycles=400)
    b, _, _, _ = run_traffic(one, cycles=400)
    c, _, _, _ = run_traffic({**one, "late": {"JOINT1_MEAS": 0.3}}, cycles=400)
    d, _, _, _ = run_traffic({**one, "seed": 12}, cycles=400)
    force = [e for e in a.events if e.frame == "FORCE_MEAS"]
    assert a.events == b.events and len(force) > 25
    assert [e for e in c.events if e.frame == "FORCE_MEAS"] == force
    assert [e for e in d.events if e.frame == "FORCE_MEAS"] != force


def test_every_kind_at_one_rate_and_seed_hits_the_same_frames() -> None:
    """One draw per frame whatever the kind: a kind's rate picks the same frames for all
    kinds, so runs that differ only in the kind are comparable frame for frame."""
    hit = {kind: [e.cycle for e in run_traffic({kind: {"JOINT1_MEAS": 0.1}, "seed": 4,
                                                "active_from": "first_frame"},
                                               cycles=300)[0].events]
           for kind in ("drop", "late", "duplicate", "corrupt")}
    assert len(set(map(tuple, hit.values()))) == 1 and len(hit["drop"]) > 10


# --------------------------------------------------------------------------- the spec
def test_spec_from_a_campaign_dict_round_trips() -> None:
    spec = WireFaults.from_dict({"drop": {"FORCE_MEAS": 0.01}, "late": {"JOINT1_MEAS": 0.02},
                                 "measurement_delay_cycles": 1, "seed": 7})
    assert spec.rate("drop", "FORCE_MEAS") == 0.01 and spec.rate("late", "FORCE_MEAS") == 0.0
    assert spec.measurement_delay_cycles == 1 and spec.seed == 7
    assert WireFaults.from_dict(spec.to_dict()) == spec
    assert hash(spec) == hash(WireFaults.from_dict(spec.to_dict()))
    # rate-0 entries are no fault: such a spec is the empty one
    assert WireFaults.from_dict({"drop": {"FORCE_MEAS": 0.0}}) == WireFaults()
    assert WireFaults().injects_nothing and not spec.injects_nothing


@pytest.mark.parametrize("spec, words", [
    ({"dorp": {"FORCE_MEAS": 0.1}}, ["'dorp'", "drop", "measurement_delay_cycles"]),
    ({"drop": {"FORCE_MEA": 0.1}}, ["drop.FORCE_MEA", "FORCE_MEAS", "JOINT1_MEAS"]),
    ({"drop": {"FORCE_MEAS": 1.5}}, ["drop.FORCE_MEAS", "1.5", "[0, 1]"]),
    ({"drop": {"FORCE_MEAS": -0.1}}, ["drop.FORCE_MEAS", "[0, 1]"]),
    ({"drop": {"FORCE_MEAS": float("nan")}}, ["drop.FORCE_MEAS", "[0, 1]"]),
    ({"drop": {"FORCE_MEAS": True}}, ["drop.FORCE_MEAS", "[0, 1]"]),
    ({"drop": {"FORCE_MEAS": "0.1"}}, ["drop.FORCE_MEAS", "[0, 1]"]),
    ({"drop": 0.1}, ["drop", "frame names to rates"]),
    ({"drop": {"FORCE_MEAS": 0.7}, "corrupt": {"FORCE_MEAS": 0.5}},
     ["FORCE_MEAS", "1.2", "drop 0.7", "corrupt 0.5", "at most 1"]),
    ({"measurement_delay_cycles": -1}, ["measurement_delay_cycles", ">= 0"]),
    ({"measurement_delay_cycles": 1.5}, ["measurement_delay_cycles", "whole"]),
    ({"seed": -3}, ["seed", ">= 0"]),
    ({"replay_age": 0}, ["replay_age", ">= 1"]),
    ({"delay_frames": ["JOINT1_MEAS", "JOINT3_MEAS"]}, ["delay_frames", "JOINT3_MEAS"]),
    ({"delay_frames": "JOINT1_MEAS"}, ["delay_frames", "list"]),
    ({"active_from": "now"}, ["active_from", "running", "first_frame"]),
])
def test_a_bad_spec_is_refused_naming_the_key_and_what_is_allowed(spec, words) -> None:
    with pytest.raises(ValueError) as refused:
        WireFaults.from_dict(spec)
    for word in words:
        assert word in str(refused.value)


def test_a_kind_given_directly_is_checked_too() -> None:
    with pytest.raises(ValueError, match="unknown fault kind 'lost'"):
        WireFaults(rates=(FaultRate("lost", "SYNC", 0.1),))
    with pytest.raises(ValueError, match="drop.SYNC is given twice"):
        WireFaults(rates=(FaultRate("drop", "SYNC", 0.1), FaultRate("drop", "SYNC", 0.2)))


# --------------------------------------------------------------------------- the paper run
@pytest.fixture(scope="module")
def scenario():
    return load_scenario()


def frames(rec) -> list[tuple[str, float, int, bytes]]:
    return [(f.direction, f.timestamp, f.msg.arbitration_id, bytes(f.msg.data))
            for f in rec.frames]


def assert_same_run(a, b) -> None:
    for name, x in a.arrays().items():
        assert np.array_equal(x, b.arrays()[name]), name
    assert frames(a) == frames(b)


@pytest.mark.parametrize("variant", VARIANTS, ids=lambda v: v.name)
def test_all_rates_zero_is_bit_identical_to_no_layer(scenario, variant) -> None:
    plain = run_loopback(scenario, variant)
    zero = {kind: {n: 0.0 for n in ("JOINT1_MEAS", "JOINT2_MEAS", "FORCE_MEAS",
                                    "TASK_SETPOINT", "SYNC", "TORQUE_CMD")}
            for kind in FAULT_KINDS}
    # a frame the paper run never sends, named at rate 1: nothing of it may leak elsewhere
    zero["drop"]["PARAM_REQUEST"] = 1.0
    run = run_loopback_with_faults(scenario, variant, WireFaults.from_dict({**zero, "seed": 9}))
    assert plain.stop_reason == run.record.stop_reason == "completed"
    assert_same_run(plain, run.record)
    assert run.injected == {} and run.events == ()


def test_the_same_seed_gives_the_same_run_and_another_seed_another(scenario) -> None:
    spec = {"drop": {"JOINT1_MEAS": 0.01}, "late": {"JOINT2_MEAS": 0.01},
            "duplicate": {"TASK_SETPOINT": 0.05}, "corrupt": {"JOINT1_MEAS": 0.01},
            "replay": {"JOINT2_MEAS": 0.01}, "reorder": {"JOINT1_MEAS": 0.05}, "seed": 21}
    a = run_loopback_with_faults(scenario, VARIANTS[0], WireFaults.from_dict(spec))
    b = run_loopback_with_faults(scenario, VARIANTS[0], WireFaults.from_dict(spec))
    c = run_loopback_with_faults(scenario, VARIANTS[0], WireFaults.from_dict({**spec, "seed": 22}))
    assert a.events == b.events and len(a.events) > 50
    assert_same_run(a.record, b.record)
    assert c.events != a.events
    assert not np.array_equal(c.record.tau_cmd, a.record.tau_cmd)


def _drive_limits(scenario):
    fw = drivecore.load("f32")
    cfg = firmware_config(fw, scenario, VARIANTS[0])
    limits = fw.ffi.new("hdc_drive_limits *")
    fw.lib.hdc_drive_default_limits(cfg, limits)
    return limits


def test_all_force_frames_lost_fault_the_drive_to_zero_torque(scenario) -> None:
    run = run_loopback_with_faults(scenario, VARIANTS[0],
                                   WireFaults.from_dict({"drop": {"FORCE_MEAS": 1.0}}))
    rec = run.record
    status = last_drive_status(rec)
    assert "FORCE_LOST" in fault_names(int(status["fault_bits"]))
    assert rec.stop_reason.startswith("drive left RUNNING for FAULT")
    # detected by supervision (the stream's age), not by E2E: no frame came to check
    assert status["e2e_errors"] == 0
    first = run.events[0].cycle - run.running_cycle       # record index of the first loss
    ratio = scenario.controller.joint_ratio
    assert first == ratio                                 # the first task cycle after t = 0
    zero = np.flatnonzero(np.all(rec.tau_cmd[first:] == 0.0, axis=1)) + first
    # the last good force came at t = 0 (index 0): zero torque once it is older than
    # force_max_age, not a cycle later, and zero from then on (the fault is latched)
    assert zero.size and zero[0] <= _drive_limits(scenario).force_max_age + 1
    assert np.all(rec.tau_cmd[zero[0]:] == 0.0)
    assert np.all(rec.drive_state[zero[0]:] != RUNNING)


class Resealed(can.BusABC):
    """A bus that recomputes every frame's E2E CRC on its way in (for the cycle it is of: the
    SYNCs passed so far, the bench counts from 0): what a drive that ignored the CRC would
    see. The check of the test itself: a corruption must reach the value."""

    def __init__(self, inner: can.BusABC) -> None:
        self.inner = inner
        self._ids = {PROTO.layout(n).frame_id: PROTO.sender(n).config.data_ids
                     for n in ("FORCE_MEAS",)}
        self.cycle = 0
        super().__init__(channel="resealed")

    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        ids = self._ids.get(msg.arbitration_id)
        if ids is not None:
            data = bytearray(msg.data)
            data[0] = profile2_crc(data[1:], ids[data[1] & 0x0F] ^ cycle_fold(self.cycle))
            msg = can.Message(arbitration_id=msg.arbitration_id, is_extended_id=False,
                              dlc=msg.dlc, data=data)
        self.cycle += msg.arbitration_id == ID["SYNC"]
        self.inner.send(msg, timeout)

    def recv(self, timeout: float | None = None) -> can.Message | None:
        return self.inner.recv(timeout)

    def _recv_internal(self, timeout: float | None) -> tuple[can.Message | None, bool]:
        return self.inner.recv(timeout), False

    def shutdown(self) -> None:
        self.inner.shutdown()
        super().shutdown()


def _run_on(scenario, faults: WireFaults, wrap: Callable[[can.BusABC], can.BusABC]):
    fw = drivecore.load("f32")
    drive = InProcessDrive(None, firmware_config(fw, scenario, VARIANTS[0]), fw)
    with WireFaultBus(wrap(SynchronousBus(drive)), faults) as bus:
        return Bench(scenario, bus).run(), bus


def test_the_drive_never_acts_on_a_corrupted_force_frame(scenario) -> None:
    """Corrupting FORCE_MEAS frames or dropping the same frames (same seed and rate: the same
    frames) gives the same torques, cycle for cycle: a corrupted reading is never used. The
    drive counts each corrupted frame as an E2E error. Few enough (seed 0) that no two fall
    in one window of the stream's E2E state machine, which would fault the drive instead."""
    rate = {"FORCE_MEAS": 0.05}
    drop = run_loopback_with_faults(scenario, VARIANTS[0],
                                    WireFaults.from_dict({"drop": rate, "seed": 0}))
    bad = run_loopback_with_faults(scenario, VARIANTS[0],
                                   WireFaults.from_dict({"corrupt": rate, "seed": 0}))
    n = bad.injected["corrupt"]["FORCE_MEAS"]
    assert [e.cycle for e in bad.events] == [e.cycle for e in drop.events] and n >= 5
    assert drop.record.stop_reason == bad.record.stop_reason == "completed"
    assert np.array_equal(bad.record.tau_cmd, drop.record.tau_cmd)
    assert bad.record.drive_e2e_errors == n and drop.record.drive_e2e_errors == 0
    # not vacuous: the same corruptions with the CRC made good again move the torques
    sealed, _ = _run_on(scenario, WireFaults.from_dict({"corrupt": rate, "seed": 0}), Resealed)
    assert not np.array_equal(sealed.tau_cmd, drop.record.tau_cmd)


def test_a_one_cycle_measurement_delay_still_completes_the_task(scenario) -> None:
    run = run_loopback_with_faults(scenario, VARIANTS[0],
                                   WireFaults.from_dict({"measurement_delay_cycles": 1}))
    rec = run.record
    m = run_metrics(rec)
    print("measurement delay 1 cycle:", m["force"], m["velocity"], m["torque"])
    assert rec.stop_reason == "completed"
    assert len(rec.t) == round(scenario.task.duration / rec.joint_period)
    assert np.all(np.isfinite(rec.tau_cmd))
    assert np.all(np.abs(rec.tau_cmd) <= rec.torque_limit)
    # every cycle's after t = 0, and the bench's closing one (DISABLE)
    assert run.injected["delay"]["JOINT1_MEAS"] == len(rec.t)
    assert rec.drive_e2e_errors == 0      # a steady delay loses and repeats nothing


@pytest.mark.parametrize("frame, age", [("JOINT1_MEAS", 16), ("JOINT1_MEAS", 15),
                                        ("FORCE_MEAS", 16), ("TASK_SETPOINT", 16)])
def test_a_replayed_measurement_is_refused_like_a_lost_one(scenario, frame, age) -> None:
    """Issue 14: a measurement replayed 16 frames later passed the drive's E2E check (the 4-bit
    counter wraps) and was acted on; 15 later it passed as "one lost". The frames are
    cycle-bound now: each replay fails its CRC's fold or its cycle window and is counted, and
    the torques are those of a run that lost the same frames (replay, drop and corrupt hit the
    same frames at one rate and seed)."""
    rate = {frame: 0.05}
    drop = run_loopback_with_faults(scenario, VARIANTS[0],
                                    WireFaults.from_dict({"drop": rate, "seed": 0}))
    bad = run_loopback_with_faults(scenario, VARIANTS[0],
                                   WireFaults.from_dict({"replay": rate, "seed": 0,
                                                         "replay_age": age}))
    replayed = bad.injected["replay"][frame]
    lost = bad.injected.get("drop", {}).get(frame, 0)      # nothing that old to replay yet
    assert [e.cycle for e in bad.events] == [e.cycle for e in drop.events]
    assert replayed + lost == drop.injected["drop"][frame] and replayed >= 5
    assert drop.record.stop_reason == bad.record.stop_reason == "completed"
    assert bad.record.drive_e2e_errors == replayed and drop.record.drive_e2e_errors == 0
    assert np.array_equal(bad.record.tau_cmd, drop.record.tau_cmd)
