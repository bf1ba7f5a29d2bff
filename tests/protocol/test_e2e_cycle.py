"""Cycle-bound streams (protocol/README.md, "Cycle-bound streams"): a frame carries its joint
cycle n (counter n mod 16, the data ID XOR (n / 16) mod 250, TASK_SETPOINT n whole), and the
receiver takes it only in its cycle window and only if it is newer than the last accepted. The
C check (hdc_e2e_p02_check_cycle) and the Python one (E2EReceiver.check_cycle) judge every frame
alike, and no frame from an earlier cycle -- late, replayed at any age up to the fold's 4000
cycles, repeated -- is ever accepted, while a frame of a cycle a few lost SYNCs ahead is."""
from __future__ import annotations

import random

import pytest

from protocol.codec import E2EStatus, Protocol, e2e_config
from protocol.e2e import CYCLE_MODULUS, E2EReceiver, check_profile2_crc, cycle_fold

from .test_e2e_c import c_check, cfg_of, new_rx

USABLE = (E2EStatus.OK, E2EStatus.INITIAL)


def frame_of(proto: Protocol, name: str, cycle: int, value: float = 0.5) -> bytes:
    """The frame the sender sends in joint cycle `cycle` (its payload carries `value`)."""
    proto.open_cycle(cycle)
    if name == "TASK_SETPOINT":
        return bytes(proto.encoder(name)(2, value, 0.01).data)
    return bytes(proto.encoder(name)(value, 0.0).data)


@pytest.mark.parametrize("name", ["JOINT1_MEAS", "FORCE_MEAS", "TASK_SETPOINT"])
def test_the_fold_is_the_cycles_epoch_and_repeats_every_4000_cycles(db, name: str) -> None:
    ids = e2e_config(db.get_message_by_name(name)).data_ids
    proto = Protocol()
    for n in (0, 15, 16, 3999, 4000, 4015, 59999):
        data = frame_of(proto, name, n)
        assert data[1] & 0x0F == n % 16
        assert check_profile2_crc(data, ids[n % 16] ^ ((n // 16) % 250))
        assert cycle_fold(n) == cycle_fold(n + 4000 if n + 4000 < CYCLE_MODULUS else n)
    assert cycle_fold(15) == 0 and cycle_fold(16) == 1 and cycle_fold(59999) == 249
    assert {cycle_fold(n) for n in range(0, 4000, 16)} == set(range(250))   # one fold each


@pytest.mark.parametrize("name", ["JOINT1_MEAS", "FORCE_MEAS", "TASK_SETPOINT"])
@pytest.mark.parametrize("start", [100, 59990])      # the count's wrap inside the run too
def test_no_earlier_frame_is_accepted_at_any_age(fw, db, name: str, start: int) -> None:
    """A stream accepted up to cycle r; then every frame of every earlier cycle (ages 1 ..
    600), in C and in Python: none is usable, none moves the reference, and the frame of r + 1
    still is."""
    cfg = cfg_of(fw, db, name)
    sender = Protocol()
    frames = [frame_of(sender, name, (start + k) % CYCLE_MODULUS, value=k * 1e-3)
              for k in range(601)]
    r = (start + 600) % CYCLE_MODULUS
    rx_c = new_rx(fw)
    rx_py = E2EReceiver(e2e_config(db.get_message_by_name(name)))
    assert c_check(fw, cfg, rx_c, frames[600], r) == E2EStatus.INITIAL
    assert rx_py.check_cycle(frames[600], r) == E2EStatus.INITIAL
    for receiver_cycle in (r, (r + 1) % CYCLE_MODULUS):
        for age, old in enumerate(reversed(frames)):
            c = c_check(fw, cfg, rx_c, old, receiver_cycle)
            py = rx_py.check_cycle(old, receiver_cycle)
            assert c == py, f"age {age}: C {c.name}, Python {py.name}"
            assert c not in USABLE, f"a frame {age} cycles old was accepted"
        assert rx_c.last_request == rx_py.last_request == r
    nxt = frame_of(sender, name, (r + 1) % CYCLE_MODULUS)
    assert c_check(fw, cfg, rx_c, nxt, (r + 1) % CYCLE_MODULUS) == E2EStatus.OK


def test_statuses_of_a_joint_stream(fw, db) -> None:
    """The window is the receiver's cycle r .. r + 3 (up to three SYNCs lost); a late frame is
    stale, a repeated one REPEATED, a replay from 16 cycles back fails its CRC's fold (then
    holds for n - 16: WRONG_SEQUENCE), an older one or a corrupted one WRONG_CRC."""
    cfg = cfg_of(fw, db, "JOINT1_MEAS")
    tx = Protocol()
    f = {n: frame_of(tx, "JOINT1_MEAS", n, value=n * 1e-3) for n in range(60, 130)}
    corrupted = bytearray(f[101])
    corrupted[4] ^= 0x10
    rx = new_rx(fw)
    py = E2EReceiver(e2e_config(db.get_message_by_name("JOINT1_MEAS")))
    steps = [  # (frame, receiver's cycle, status)
        (f[100], 100, E2EStatus.INITIAL),
        (f[100], 100, E2EStatus.REPEATED),          # a duplicate
        (f[100], 101, E2EStatus.WRONG_SEQUENCE),    # late: after the SYNC of its cycle
        (f[85], 101, E2EStatus.WRONG_SEQUENCE),     # replayed 16 cycles after its cycle
        (f[84], 101, E2EStatus.WRONG_CRC),          # 17 after: no cycle of its counter
        (f[101 - 32], 101, E2EStatus.WRONG_CRC),    # replayed 32 cycles after: another fold
        (bytes(corrupted), 101, E2EStatus.WRONG_CRC),
        (f[103], 101, E2EStatus.OK),                # two SYNCs lost: 2 ahead, accepted
        (f[102], 101, E2EStatus.WRONG_SEQUENCE),    # older than the last accepted
        (f[108], 104, E2EStatus.WRONG_SEQUENCE),    # 4 ahead: beyond the window
        (f[107], 104, E2EStatus.OK),                # 3 ahead
        (f[124], 123, E2EStatus.OK),                # after a gap: the window moved on
    ]
    for frame, cycle, status in steps:
        assert c_check(fw, cfg, rx, frame, cycle) == status, (cycle, status)
        assert py.check_cycle(frame, cycle) == status, (cycle, status)
    assert rx.last_request == py.last_request == 124
    assert rx.error_count == py.error_count == 8


def test_a_set_point_carries_its_cycle_and_may_be_late(fw, db) -> None:
    """TASK_SETPOINT comes from a host that need not be real time: up to 1000 cycles late is
    taken if it is newer than the last, more is not; a stamp the counter contradicts is not a
    frame this protocol writes."""
    cfg = cfg_of(fw, db, "TASK_SETPOINT")
    tx = Protocol()
    rx = new_rx(fw)
    py = E2EReceiver(e2e_config(db.get_message_by_name("TASK_SETPOINT")))
    r = 30_000
    for n, status in ((r - 1001, E2EStatus.WRONG_SEQUENCE), (r - 1000, E2EStatus.INITIAL),
                      (r - 990, E2EStatus.OK), (r - 995, E2EStatus.WRONG_SEQUENCE),
                      (r - 990, E2EStatus.REPEATED), (r + 3, E2EStatus.OK),
                      (r + 4, E2EStatus.WRONG_SEQUENCE)):
        frame = frame_of(tx, "TASK_SETPOINT", n)
        assert int.from_bytes(frame[6:8], "little") == n
        assert c_check(fw, cfg, rx, frame, r) == status, n
        assert py.check_cycle(frame, r) == status, n
    # the stamp says another cycle than the counter (its CRC made good): refused
    bad = bytearray(frame_of(tx, "TASK_SETPOINT", r + 2))
    bad[6] ^= 0x01
    ids = e2e_config(db.get_message_by_name("TASK_SETPOINT")).data_ids
    from protocol.e2e import profile2_crc
    bad[0] = profile2_crc(bad[1:], ids[bad[1] & 0x0F] ^ cycle_fold(r + 3))
    assert c_check(fw, cfg, rx, bytes(bad), r) == E2EStatus.WRONG_CRC
    assert py.check_cycle(bytes(bad), r) == E2EStatus.WRONG_CRC


def test_c_and_python_agree_on_random_traffic(fw, db) -> None:
    """A random mix of in-order, lost, late, repeated, replayed and corrupted frames and a
    receiver that moves on, lost SYNCs included: every status equal."""
    rng = random.Random(14)
    for name in ("JOINT2_MEAS", "TASK_SETPOINT"):
        cfg = cfg_of(fw, db, name)
        tx, rx, py = Protocol(), new_rx(fw), E2EReceiver(e2e_config(db.get_message_by_name(name)))
        sent: list[bytes] = []
        r = 59_000
        for _ in range(4000):
            r = (r + (1 if rng.random() < 0.95 else rng.randint(2, 6))) % CYCLE_MODULUS
            n = (r + rng.choice((0, 0, 0, 0, 1, 2, -1, 4))) % CYCLE_MODULUS
            frame = frame_of(tx, name, n, value=rng.uniform(-1, 1))
            sent.append(frame)
            pick = rng.random()
            if pick < 0.1 and len(sent) > 40:
                frame = rng.choice(sent[:-1])
            elif pick < 0.15:
                b = bytearray(frame)
                b[rng.randrange(len(b))] ^= 1 << rng.randrange(8)
                frame = bytes(b)
            assert c_check(fw, cfg, rx, frame, r) == py.check_cycle(frame, r)
            assert rx.last_request == py.last_request
        assert rx.error_count == py.error_count > 100


def test_bad_arguments(fw, db) -> None:
    ffi, lib = fw.ffi, fw.lib
    joint, sync = cfg_of(fw, db, "JOINT1_MEAS"), cfg_of(fw, db, "SYNC")
    rx, tx = new_rx(fw), ffi.new("hdc_e2e_p02_tx_state_t *")
    frame = ffi.new("uint8_t[8]", bytes(range(8)))
    assert lib.hdc_e2e_p02_check_cycle(joint, rx, frame, 8, 60000) == E2EStatus.BAD_ARGUMENT
    assert lib.hdc_e2e_p02_check_cycle(sync, rx, frame, 4, 1) == E2EStatus.BAD_ARGUMENT
    assert lib.hdc_e2e_p02_check_cycle(joint, rx, frame, 7, 1) == E2EStatus.BAD_LENGTH
    # a cycle-bound stream has no counter of its own: the plain calls refuse it
    assert lib.hdc_e2e_p02_check(joint, rx, frame, 8) == E2EStatus.BAD_ARGUMENT
    assert lib.hdc_e2e_p02_protect(joint, tx, frame, 8) == E2EStatus.BAD_ARGUMENT
    assert lib.hdc_e2e_p02_protect_cycle(sync, frame, 4, 1) == E2EStatus.BAD_ARGUMENT
    assert lib.hdc_e2e_p02_protect_cycle(joint, frame, 8, 60000) == E2EStatus.BAD_ARGUMENT
    assert bytes(frame) == bytes(range(8))
    for fields in ({"cycle_bound": 1, "cycle_ahead": 8, "cycle_late": 8},     # > 16 cycles
                   {"cycle_bound": 2}, {"cycle_bound": 0, "cycle_ahead": 1},
                   {"cycle_bound": 1, "cycle_stamp_byte": 7},                # past the frame
                   {"cycle_bound": 1, "cycle_stamp_byte": 6, "cycle_late": 1001}):
        bad = ffi.new("hdc_e2e_p02_config_t *", {"length": 8, "max_delta_counter": 2, **fields})
        assert lib.hdc_e2e_p02_check_cycle(bad, rx, frame, 8, 1) == E2EStatus.BAD_ARGUMENT, fields
    ok = ffi.new("hdc_e2e_p02_config_t *", {"length": 8, "max_delta_counter": 2,
                                           "cycle_bound": 1, "cycle_ahead": 3, "cycle_late": 12})
    assert lib.hdc_e2e_p02_protect_cycle(ok, frame, 8, 5) == E2EStatus.OK
