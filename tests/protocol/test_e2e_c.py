"""The C E2E profile 2 (e2e_p02.c) against cantools' implementation, and its receiver rules."""
from __future__ import annotations

import random

import crccheck
import pytest
from cantools.autosar.end_to_end import apply_profile2_crc, check_profile2_crc, \
    compute_profile2_crc

from protocol.codec import E2EStatus, e2e_config
from protocol.e2e import cycle_fold

NAMES = ["EMERGENCY_STOP", "DRIVE_COMMAND", "SYNC", "JOINT1_MEAS", "JOINT2_MEAS", "TORQUE_CMD",
         "FORCE_MEAS", "TASK_SETPOINT", "DRIVE_STATUS", "PARAM_RESPONSE", "PARAM_REQUEST"]


def cfg_of(fw, db, name: str):
    cfg = fw.lib.hdc_can_e2e_config(db.get_message_by_name(name).frame_id)
    assert cfg != fw.ffi.NULL
    return cfg


def c_check(fw, cfg, rx, frame: bytes, cycle: int | None = None) -> E2EStatus:
    """The C check of a frame; a cycle-bound stream's takes the receiver's cycle."""
    if cfg.cycle_bound:
        assert cycle is not None, "a cycle-bound frame is judged by the receiver's cycle"
        return E2EStatus(fw.lib.hdc_e2e_p02_check_cycle(cfg, rx, frame, len(frame), cycle))
    return E2EStatus(fw.lib.hdc_e2e_p02_check(cfg, rx, frame, len(frame)))


def c_protect(fw, cfg, tx, payload: bytes, cycle: int | None = None) -> bytes:
    """The C protection of a payload; a cycle-bound stream's for joint cycle `cycle`."""
    buf = fw.ffi.new("uint8_t[]", payload)
    if cfg.cycle_bound:
        assert cycle is not None, "a cycle-bound frame carries its cycle"
        assert fw.lib.hdc_e2e_p02_protect_cycle(cfg, buf, len(payload), cycle) == E2EStatus.OK
    else:
        assert fw.lib.hdc_e2e_p02_protect(cfg, tx, buf, len(payload)) == E2EStatus.OK
    return bytes(fw.ffi.buffer(buf, len(payload)))


def new_rx(fw):
    rx = fw.ffi.new("hdc_e2e_p02_rx_state_t *")
    assert fw.lib.hdc_e2e_p02_rx_init(rx) == E2EStatus.OK
    return rx


def test_status_values_match_python(fw) -> None:
    for status in E2EStatus:
        assert getattr(fw.lib, f"HDC_E2E_{status.name}") == status.value
    assert fw.lib.HDC_E2E_STATUS_COUNT == len(E2EStatus)


def test_crc8h2f_check_value_and_chaining(fw) -> None:
    assert fw.lib.hdc_e2e_crc8h2f(b"123456789", 9, 0, True) == 0xDF
    rng = random.Random(1)
    for _ in range(200):
        data = bytes(rng.randrange(256) for _ in range(rng.randrange(0, 12)))
        ref = crccheck.crc.Crc8Autosar().calc(data)
        assert fw.lib.hdc_e2e_crc8h2f(data, len(data), 0, True) == ref
        cut = rng.randrange(len(data) + 1)
        first = fw.lib.hdc_e2e_crc8h2f(data[:cut], cut, 0, True)
        assert fw.lib.hdc_e2e_crc8h2f(data[cut:], len(data) - cut, first, False) == ref
    assert fw.lib.hdc_e2e_crc8h2f(fw.ffi.NULL, 5, 0, True) == \
        crccheck.crc.Crc8Autosar().calc(b"")


def test_generated_config_equals_the_dbc(fw, db) -> None:
    for m in db.messages:
        cfg, ref = fw.lib.hdc_can_e2e_config(m.frame_id), e2e_config(m)
        assert list(cfg.data_id_list) == list(ref.data_ids)
        assert (cfg.length, cfg.max_delta_counter) == (ref.length, ref.max_delta_counter)
        assert (bool(cfg.cycle_bound), cfg.cycle_ahead, cfg.cycle_late, cfg.cycle_stamp_byte) \
            == (ref.cycle_bound, ref.cycle_ahead, ref.cycle_late, ref.cycle_stamp_byte)
        assert getattr(fw.lib, f"HDC_CAN_ID_{m.name}") == m.frame_id
    assert fw.lib.hdc_can_e2e_config(0x7FF) == fw.ffi.NULL
    assert fw.lib.HDC_CAN_E2E_FRAME_COUNT == len(db.messages)


@pytest.mark.parametrize("name", NAMES)
def test_crc_protect_and_check_agree_with_cantools(fw, db, name: str) -> None:
    rng = random.Random(name)
    cfg, ref = cfg_of(fw, db, name), e2e_config(db.get_message_by_name(name))
    crc = fw.ffi.new("uint8_t *")
    tx = fw.ffi.new("hdc_e2e_p02_tx_state_t *")
    rx_c, rx_tools = new_rx(fw), new_rx(fw)
    # a cycle-bound stream: frame i is of cycle i, its data ID XOR the cycle's fold (cantools
    # knows no fold: it is handed the XORed data ID); the cycles run across the count's wrap
    first = 59800 if ref.cycle_bound else 0
    for i in range(300):
        payload = bytes(rng.randrange(256) for _ in range(ref.length))
        counter = payload[1] & 0x0F
        assert fw.lib.hdc_e2e_p02_compute_crc(cfg, payload, len(payload), crc) == E2EStatus.OK
        assert crc[0] == compute_profile2_crc(payload, ref.data_ids[counter])
        n = (first + i) % 60000
        fold = cycle_fold(n) if ref.cycle_bound else 0
        # C protects, cantools checks.
        frame = c_protect(fw, cfg, tx, payload, n)
        assert frame[1] & 0x0F == n % 16 and frame[1] & 0xF0 == payload[1] & 0xF0
        at = ref.cycle_stamp_byte
        if at:
            assert frame[at:at + 2] == n.to_bytes(2, "little")
            assert frame[2:at] + frame[at + 2:] == payload[2:at] + payload[at + 2:]
        else:
            assert frame[2:] == payload[2:]
        assert check_profile2_crc(frame, ref.data_ids[n % 16] ^ fold) is True
        assert c_check(fw, cfg, rx_c, frame, n) == (E2EStatus.INITIAL if i == 0 else E2EStatus.OK)
        # cantools protects, C checks.
        raw = bytearray(frame)
        tools = bytes(apply_profile2_crc(bytes(raw), ref.data_ids[n % 16] ^ fold))
        assert tools == frame
        assert c_check(fw, cfg, rx_tools, tools, n) == (E2EStatus.INITIAL if i == 0
                                                         else E2EStatus.OK)
    assert rx_c.error_count == 0 and rx_tools.error_count == 0


def test_a_frame_does_not_pass_as_another_message(fw, db) -> None:
    # Same length, same bytes, different data IDs: the CRC must tell them apart.
    tx = fw.ffi.new("hdc_e2e_p02_tx_state_t *")
    frame = c_protect(fw, cfg_of(fw, db, "JOINT1_MEAS"), tx, bytes(range(8)), 0)
    rx = new_rx(fw)
    assert c_check(fw, cfg_of(fw, db, "JOINT2_MEAS"), rx, frame, 0) == E2EStatus.WRONG_CRC
    frame = c_protect(fw, cfg_of(fw, db, "TORQUE_CMD"), tx, bytes(range(8)))
    assert c_check(fw, cfg_of(fw, db, "DRIVE_STATUS"), rx, frame) == E2EStatus.WRONG_CRC


def stream(fw, cfg, n: int, length: int) -> list[bytes]:
    tx = fw.ffi.new("hdc_e2e_p02_tx_state_t *")
    return [c_protect(fw, cfg, tx, bytes([0, 0x30]) + bytes([k]) * (length - 2))
            for k in range(n)]


def test_receiver_detects_and_counts_every_failure(fw, db) -> None:
    cfg = cfg_of(fw, db, "TORQUE_CMD")  # max delta counter 2: one lost frame tolerated
    f = stream(fw, cfg, 20, 8)
    rx = new_rx(fw)
    assert rx.last_status == E2EStatus.NO_NEW_DATA
    assert fw.lib.hdc_e2e_p02_check_no_new_data(rx) == E2EStatus.NO_NEW_DATA
    corrupted = bytearray(f[1])
    corrupted[5] ^= 0x04
    expected = [
        (f[0], E2EStatus.INITIAL),
        (bytes(corrupted), E2EStatus.WRONG_CRC),
        (f[1], E2EStatus.OK),
        (f[1], E2EStatus.REPEATED),
        (f[3], E2EStatus.OK_SOME_LOST),     # f[2] lost
        (f[7], E2EStatus.WRONG_SEQUENCE),   # 3 lost: too many, stream re-anchored on f[7]
        (f[8], E2EStatus.OK),
        (f[9][:7], E2EStatus.BAD_LENGTH),
        (f[9] + b"\x00", E2EStatus.BAD_LENGTH),
        (f[9], E2EStatus.OK),
    ]
    for frame, status in expected:
        assert c_check(fw, cfg, rx, frame) == status, status
        assert rx.last_status == status
    counts = {s: 0 for s in E2EStatus}
    for _, s in expected:
        counts[s] += 1
    counts[E2EStatus.NO_NEW_DATA] += 1
    assert [rx.status_count[s] for s in E2EStatus] == [counts[s] for s in E2EStatus]
    assert rx.error_count == 5 and rx.lost_count == 1
    assert fw.lib.hdc_e2e_status_usable(E2EStatus.OK_SOME_LOST)
    assert not fw.lib.hdc_e2e_status_usable(E2EStatus.REPEATED)


def test_counter_wraps_modulo_16(fw, db) -> None:
    cfg = cfg_of(fw, db, "SYNC")
    rx = new_rx(fw)
    statuses = [c_check(fw, cfg, rx, frame) for frame in stream(fw, cfg, 40, 4)]
    assert statuses == [E2EStatus.INITIAL] + [E2EStatus.OK] * 39


def test_event_frames_accept_gaps_but_not_repeats(fw, db) -> None:
    cfg = cfg_of(fw, db, "DRIVE_COMMAND")  # max delta counter 15
    f = stream(fw, cfg, 16, 5)
    rx = new_rx(fw)
    assert [c_check(fw, cfg, rx, f[k]) for k in (0, 15, 15)] == \
        [E2EStatus.INITIAL, E2EStatus.OK_SOME_LOST, E2EStatus.REPEATED]


def test_bad_arguments_are_rejected_without_writing(fw, db) -> None:
    ffi, lib = fw.ffi, fw.lib
    cfg = cfg_of(fw, db, "SYNC")
    rx, tx = new_rx(fw), ffi.new("hdc_e2e_p02_tx_state_t *")
    frame = ffi.new("uint8_t[4]", b"\x11\x22\x33\x44")
    assert lib.hdc_e2e_p02_check(ffi.NULL, rx, frame, 4) == E2EStatus.BAD_ARGUMENT
    assert lib.hdc_e2e_p02_check(cfg, rx, ffi.NULL, 4) == E2EStatus.BAD_ARGUMENT
    assert lib.hdc_e2e_p02_check(cfg, ffi.NULL, frame, 4) == E2EStatus.BAD_ARGUMENT
    assert rx.error_count == 2 and rx.status_count[E2EStatus.BAD_ARGUMENT] == 2
    assert lib.hdc_e2e_p02_protect(cfg, tx, frame, 3) == E2EStatus.BAD_LENGTH
    assert lib.hdc_e2e_p02_protect(cfg, ffi.NULL, frame, 4) == E2EStatus.BAD_ARGUMENT
    assert lib.hdc_e2e_p02_protect(ffi.NULL, tx, frame, 4) == E2EStatus.BAD_ARGUMENT
    assert lib.hdc_e2e_p02_compute_crc(cfg, frame, 4, ffi.NULL) == E2EStatus.BAD_ARGUMENT
    assert bytes(frame) == b"\x11\x22\x33\x44" and tx.counter == 0
    for length, max_delta in ((1, 2), (9, 2), (4, 0), (4, 16)):
        bad = ffi.new("hdc_e2e_p02_config_t *", {"length": length, "max_delta_counter": max_delta})
        assert lib.hdc_e2e_p02_protect(bad, tx, frame, 4) == E2EStatus.BAD_ARGUMENT
        assert lib.hdc_e2e_p02_check(bad, rx, frame, 4) == E2EStatus.BAD_ARGUMENT
    assert bytes(frame) == b"\x11\x22\x33\x44" and tx.counter == 0
    assert lib.hdc_e2e_p02_rx_init(ffi.NULL) == E2EStatus.BAD_ARGUMENT
    assert lib.hdc_e2e_p02_tx_init(ffi.NULL) == E2EStatus.BAD_ARGUMENT
    assert lib.hdc_e2e_p02_check_no_new_data(ffi.NULL) == E2EStatus.BAD_ARGUMENT


def test_counts_saturate(fw, db) -> None:
    cfg = cfg_of(fw, db, "SYNC")
    good = stream(fw, cfg, 1, 4)[0]
    bad = bytes([good[0] ^ 0xFF]) + good[1:]
    rx = new_rx(fw)
    rx.error_count = 0xFFFFFFFF
    rx.status_count[E2EStatus.WRONG_CRC] = 0xFFFFFFFF
    assert c_check(fw, cfg, rx, bad) == E2EStatus.WRONG_CRC
    assert rx.error_count == 0xFFFFFFFF and rx.status_count[E2EStatus.WRONG_CRC] == 0xFFFFFFFF
