"""The counter windows of issue 12 item 1: the request check (hdc_e2e_p02_check_request, a
request number = sequence * 16 + counter that must be newer than the last accepted one) and
the AUTOSAR E2E state machine of the cyclic streams, in C and in Python (protocol.e2e), frame
by frame on the same inputs."""
from __future__ import annotations

import random

import pytest

from protocol.codec import Protocol, e2e_config
from protocol.e2e import (REQUEST_NUMBER_BITS, E2EReceiver, E2EState, E2EStateMachine,
                          E2EStatus, check_profile2_crc)

from .test_e2e_c import cfg_of, new_rx

REQUESTS = ["DRIVE_COMMAND", "PARAM_REQUEST", "TRACE_READ"]


def _frame(proto: Protocol, name: str, number: int) -> tuple[bytes, int]:
    """A frame of `name` carrying request number `number`, and its sequence signal."""
    message = proto.message(name)
    values = {s.name: 0 for s in message.signals if s.name not in ("crc", "counter")}
    values["sequence"] = proto.sender(name).request_number(number)   # counter and epoch
    if "count" in values:
        values["count"] = 1
    return bytes(proto.encode(name, values).data), values["sequence"]


def _c_request(fw, cfg, rx, frame: bytes, sequence: int) -> E2EStatus:
    return E2EStatus(fw.lib.hdc_e2e_p02_check_request(cfg, rx, frame, len(frame), sequence))


@pytest.mark.parametrize("name", REQUESTS)
def test_no_earlier_request_number_is_accepted_after_a_newer_one(fw, db, name) -> None:
    proto, cfg, rx = Protocol(), cfg_of(fw, db, name), new_rx(fw)
    bits = db.get_message_by_name(name).get_signal_by_name("sequence").length + 4
    frames = [_frame(proto, name, n) for n in range(0, 300)]
    for frame, seq in frames:                                    # the session, in order
        assert _c_request(fw, cfg, rx, frame, seq).usable
    assert rx.last_request == 299
    for frame, seq in frames:                                    # every earlier one again
        assert _c_request(fw, cfg, rx, frame, seq) in (E2EStatus.WRONG_SEQUENCE,
                                                       E2EStatus.REPEATED)
    assert rx.last_request == 299                                # never walked back
    window = e2e_config(db.get_message_by_name(name)).max_delta_sequence
    assert window == 16
    frame, seq = _frame(proto, name, 299 + window + 1)           # too far ahead: refused
    assert _c_request(fw, cfg, rx, frame, seq) == E2EStatus.WRONG_SEQUENCE
    frame, seq = _frame(proto, name, 299 + window)               # window - 1 lost: taken
    assert _c_request(fw, cfg, rx, frame, seq) == E2EStatus.OK_SOME_LOST
    assert rx.last_request == (299 + window)
    assert bits < REQUEST_NUMBER_BITS


@pytest.mark.parametrize("name", REQUESTS)
def test_a_frame_from_an_earlier_wrap_fails_in_c_and_python(fw, db, name) -> None:
    """The wire carries only the low bits of the request number: a frame 2^bits - k requests
    old (k in the window) has the wire number of the k-th next one. Its epoch is in the CRC,
    so it is refused (STALE, never acted on) unless the CRC collides (1/256): of 16 such old
    frames at most a few pass, where every one passed before."""
    proto, cfg, rx = Protocol(), cfg_of(fw, db, name), new_rx(fw)
    py = E2EReceiver(e2e_config(db.get_message_by_name(name)))
    span = 1 << (db.get_message_by_name(name).get_signal_by_name("sequence").length + 4)
    base = span - 100                                      # the old frames: before the wrap
    old = [_frame(proto, name, base + i) for i in range(16)]
    frame, seq = _frame(proto, name, 0)                    # synced in epoch 0 ...
    assert _c_request(fw, cfg, rx, frame, seq) == py.check_request(frame, seq) == \
        E2EStatus.INITIAL
    rx.last_request = py.last_request = base + span - 1   # ... and counted one wrap further
    passed = 0
    for frame, seq in old:                                 # wire numbers last + 1 ..: "new"
        c, p = _c_request(fw, cfg, rx, frame, seq), py.check_request(frame, seq)
        assert c == p and rx.last_request == py.last_request
        passed += c.usable
        assert c in (E2EStatus.WRONG_SEQUENCE, E2EStatus.OK, E2EStatus.OK_SOME_LOST)
    assert passed <= 2
    # a genuine next frame of the drive's epoch is taken
    frame, seq = _frame(proto, name, int(rx.last_request) + 1)
    assert _c_request(fw, cfg, rx, frame, seq) == py.check_request(frame, seq) == E2EStatus.OK


@pytest.mark.parametrize("name", REQUESTS)
def test_epoch_zero_is_the_plain_profile2_crc_and_later_epochs_differ(fw, db, name) -> None:
    proto = Protocol()
    span = 1 << (db.get_message_by_name(name).get_signal_by_name("sequence").length + 4)
    cfg = e2e_config(db.get_message_by_name(name))
    frame, _ = _frame(proto, name, 7)
    assert check_profile2_crc(frame, cfg.data_ids[7])                  # cantools' CRC
    later, _ = _frame(proto, name, span + 7)                           # same wire number
    assert later[1:] == frame[1:] and later[0] != frame[0]
    assert check_profile2_crc(later, cfg.data_ids[7] ^ 1)


@pytest.mark.parametrize("name", REQUESTS)
def test_a_host_at_epoch_zero_is_told_stale_by_a_drive_further_on(fw, db, name) -> None:
    """A host that does not know the drive's number starts in epoch 0: its frames are refused
    as stale (answered with the drive's number), never acted on and never a silent CRC error."""
    proto, cfg, rx = Protocol(), cfg_of(fw, db, name), new_rx(fw)
    py = E2EReceiver(e2e_config(db.get_message_by_name(name)))
    span = 1 << (db.get_message_by_name(name).get_signal_by_name("sequence").length + 4)
    frame, seq = _frame(proto, name, 0)
    assert _c_request(fw, cfg, rx, frame, seq) == py.check_request(frame, seq)
    rx.last_request = py.last_request = 3 * span + 40
    for n in range(1, 60):
        frame, seq = _frame(proto, name, n)
        c = _c_request(fw, cfg, rx, frame, seq)
        assert c == py.check_request(frame, seq) == E2EStatus.WRONG_SEQUENCE, n
    assert rx.last_request == py.last_request == 3 * span + 40


def test_a_bad_sequence_or_crc_is_refused_and_counted(fw, db) -> None:
    proto, cfg, rx = Protocol(), cfg_of(fw, db, "PARAM_REQUEST"), new_rx(fw)
    frame, seq = _frame(proto, "PARAM_REQUEST", 5)
    bits = db.get_message_by_name("PARAM_REQUEST").get_signal_by_name("sequence").length
    assert _c_request(fw, cfg, rx, frame, 1 << bits) == E2EStatus.BAD_ARGUMENT   # too wide
    broken = bytes([frame[0] ^ 1]) + frame[1:]
    assert _c_request(fw, cfg, rx, broken, seq) == E2EStatus.WRONG_CRC
    plain = cfg_of(fw, db, "SYNC")                                # no sequence signal
    assert _c_request(fw, plain, rx, frame[:4], 0) == E2EStatus.BAD_ARGUMENT
    assert rx.error_count == 3 and not rx.synced


@pytest.mark.parametrize("name", REQUESTS)
def test_python_request_check_equals_c(fw, db, name) -> None:
    rng = random.Random(name)
    proto, cfg, rx = Protocol(), cfg_of(fw, db, name), new_rx(fw)
    py = E2EReceiver(e2e_config(db.get_message_by_name(name)))
    sent = []
    n = 0
    for _ in range(2000):
        n += rng.choice([1, 1, 1, 2, 5, 16, 17, 40000, 1 << 14, (1 << 20) - 3])  # wraps too
        frame, seq = _frame(proto, name, n)
        sent.append((frame, seq))
        if rng.random() < 0.3:                                    # a replay of an earlier one
            frame, seq = rng.choice(sent)
        if rng.random() < 0.05:
            frame = bytes([frame[0] ^ 0x40]) + frame[1:]
        assert _c_request(fw, cfg, rx, frame, seq) == py.check_request(frame, seq)
        assert rx.last_request == py.last_request
    assert rx.error_count == py.error_count and rx.lost_count == py.lost_count


def _c_sm(fw, db, name):
    state = fw.ffi.new("hdc_e2e_sm_check_state_t *")
    assert fw.lib.hdc_e2e_sm_init(state) == E2EStatus.OK
    return cfg_of(fw, db, name), state


def test_state_machine_config_is_the_dbcs(fw, db) -> None:
    for m in db.messages:
        c = fw.lib.hdc_can_e2e_config(m.frame_id).sm
        got = (c.window_size, c.min_ok_init, c.max_error_init, c.min_ok_valid,
               c.max_error_valid, c.min_ok_invalid, c.max_error_invalid)
        assert got == e2e_config(m).state_machine, m.name
        assert (got[0] > 0) == (m.cycle_time is not None and m.cycle_time > 0), m.name


def test_joint_stream_turns_invalid_on_spread_errors_and_recovers(fw, db) -> None:
    cfg, st = _c_sm(fw, db, "JOINT1_MEAS")
    check = fw.lib.hdc_e2e_sm_check
    assert st.state == E2EState.NODATA
    assert check(fw.ffi.addressof(cfg.sm), st, E2EStatus.INITIAL) == E2EState.INIT
    assert check(fw.ffi.addressof(cfg.sm), st, E2EStatus.OK) == E2EState.VALID
    # every other frame corrupted: never 4 lost in a row, but the 4th error in 10 is too many
    states = []
    for _ in range(4):
        states.append(check(fw.ffi.addressof(cfg.sm), st, E2EStatus.WRONG_CRC))
        states.append(check(fw.ffi.addressof(cfg.sm), st, E2EStatus.OK))
    assert states[:6] == [E2EState.VALID] * 6 and states[6] == E2EState.INVALID
    # back to VALID only after 8 good of the last 10 and no error left in the window
    for i in range(10):
        s = check(fw.ffi.addressof(cfg.sm), st, E2EStatus.OK)
        if s == E2EState.VALID:
            break
    assert s == E2EState.VALID and st.error_count == 0 and st.ok_count >= 8


@pytest.mark.parametrize("name", ["SYNC", "FORCE_MEAS", "TASK_SETPOINT", "DRIVE_STATUS"])
def test_python_state_machine_equals_c(fw, db, name) -> None:
    rng = random.Random(name)
    cfg, st = _c_sm(fw, db, name)
    py = E2EStateMachine(e2e_config(db.get_message_by_name(name)))
    statuses = list(E2EStatus)
    for _ in range(3000):
        status = rng.choice(statuses[:3] * 6 + statuses)
        assert E2EState(fw.lib.hdc_e2e_sm_check(fw.ffi.addressof(cfg.sm), st, status)) == \
            py.check(status)


def test_a_message_without_a_window_has_no_state_machine(fw, db) -> None:
    cfg, st = _c_sm(fw, db, "PARAM_REQUEST")
    assert fw.lib.hdc_e2e_sm_check(fw.ffi.addressof(cfg.sm), st, E2EStatus.OK) == \
        fw.lib.HDC_E2E_SM_DEINIT
    assert st.state == E2EState.NODATA


def _narrow_command_dbc(window: int) -> str:
    """hdc.dbc with DRIVE_COMMAND's sequence 2 bits wide (a 6-bit wire number, 64 values)."""
    from protocol.dbc import DBC_PATH
    text = DBC_PATH.read_text()
    text = text.replace(" SG_ sequence : 24|16@1+ (1,0) [0|65535] \"\" DRIVE",
                        " SG_ sequence : 24|2@1+ (1,0) [0|3] \"\" DRIVE", 1)
    old = 'BA_ "E2E_MaxDeltaSequence" BO_ 32 16;'
    assert old in text
    return text.replace(old, f'BA_ "E2E_MaxDeltaSequence" BO_ 32 {window};')


def test_a_window_of_half_the_number_space_is_refused_in_python() -> None:
    import cantools

    from protocol.dbc import ProtocolError
    for window, ok in ((31, True), (32, False), (40, False)):
        db = cantools.database.load_string(_narrow_command_dbc(window), database_format="dbc")
        message = db.get_message_by_name("DRIVE_COMMAND")
        if ok:
            assert e2e_config(message).max_delta_sequence == window
        else:
            with pytest.raises(ProtocolError, match="half"):
                e2e_config(message)


def test_a_window_of_half_the_number_space_is_refused_in_c(fw, db) -> None:
    """config_valid: max_delta_sequence below 2^(sequence_bits + 4) / 2, or every check is
    BAD_ARGUMENT (an older and a newer frame could carry one wire number)."""
    base = cfg_of(fw, db, "DRIVE_COMMAND")
    proto = Protocol()
    frame, seq = _frame(proto, "DRIVE_COMMAND", 1)
    for bits, window, ok in ((2, 31, True), (2, 32, False), (3, 63, True), (3, 64, False),
                             (16, 255, True), (17, 16, False)):
        cfg = fw.ffi.new("hdc_e2e_p02_config_t *")
        cfg[0] = base[0]
        cfg.sequence_bits = bits
        cfg.max_delta_sequence = window
        rx = new_rx(fw)
        st = _c_request(fw, cfg, rx, frame, seq & ((1 << bits) - 1))
        assert (st != E2EStatus.BAD_ARGUMENT) == ok, (bits, window, st)
