"""host.bus_log reads what python-can's loggers wrote, and counts exactly what was sent."""
from __future__ import annotations

import gzip
import math
import shutil
from collections import Counter
from pathlib import Path

import can
import numpy as np
import pytest

from protocol.bus_budget import worst_case_bits
from host.bus_log import (BusLogError, LogFileNotFound, NoDriveFrames, UnsupportedLogFormat,
                          decode_messages, drive_state_names, fault_bit_names, fault_names, read_bus_log,
                          supported_suffixes)
from protocol.codec import Protocol, load_database

from .conftest import N_CYCLES, RATIO, T_ABS0, synthetic_frames, t_rel, write_log


def test_counts_match_what_was_written(synthetic_log, synthetic):
    log = read_bus_log(synthetic_log)
    assert log.frames_by_message == synthetic.written
    assert log.accepted_by_message == synthetic.written
    assert log.frames_total == len(synthetic.messages)
    assert log.rejects_by_status == {} and log.e2e_rejects == 0
    assert log.unknown_ids == {} and log.other_frames == 0


def test_time_series_are_relative_to_the_first_frame(synthetic_log):
    log = read_bus_log(synthetic_log)
    t, tau1 = log.series("TORQUE_CMD", "tau1")
    assert len(t) == N_CYCLES
    assert t[300] == pytest.approx(t_rel(300, "TORQUE_CMD"), abs=2e-6)
    assert tau1[300] == pytest.approx(123.46, abs=0.01)
    assert np.count_nonzero(tau1) == 1
    tf, fy = log.series("FORCE_MEAS", "fy")
    assert tf[0] == 0.0 and len(tf) == N_CYCLES // RATIO
    assert fy[22] == pytest.approx(-23.0, abs=1e-4)
    # the last frame is the TORQUE_CMD of the last (non-task) cycle
    assert log.duration_s == pytest.approx(t_rel(N_CYCLES - 1, "TORQUE_CMD"), abs=2e-6)


def test_drive_states_faults_and_bus_load(synthetic_log, synthetic):
    log = read_bus_log(synthetic_log)
    names = drive_state_names()          # from the DBC, whatever the states are called
    assert [c.value for c in log.state_changes] == [0, 1, 2, 3]
    assert [c.name for c in log.state_changes] == [names[v] for v in (0, 1, 2, 3)]
    assert log.states_seen == [names[v] for v in (0, 1, 2, 3)]
    # state 1 first shows in the TORQUE_CMD of cycle 50 (it comes before that cycle's status)
    assert log.state_changes[1].t == pytest.approx(t_rel(50, "TORQUE_CMD"), abs=2e-6)
    assert log.state_changes[1].source == "TORQUE_CMD"
    assert [f.bits for f in log.fault_changes] == [0, 0x2, 0x22]
    assert log.fault_changes[1].t == pytest.approx(t_rel(500, "DRIVE_STATUS"), abs=2e-6)
    assert log.fault_bits_seen == 0x22
    table = fault_bit_names()
    assert log.fault_names_seen == tuple(table.get(b, f"BIT{b.bit_length() - 1}")
                                         for b in (0x2, 0x20))
    bits = sum(worst_case_bits(m.dlc) for m in synthetic.messages)
    assert log.bus_load.bits == bits
    assert log.bus_load.bitrate == 1_000_000
    assert log.bus_load.fraction == pytest.approx(bits / (1e6 * log.duration_s), rel=1e-6)


@pytest.mark.parametrize("suffix", [".log", ".csv", ".trc", ".asc.gz"])
def test_other_formats_python_can_reads(tmp_path, synthetic, suffix):
    if suffix == ".asc.gz":
        plain = write_log(tmp_path / "run.asc", synthetic.messages)
        path = tmp_path / "run.asc.gz"
        with plain.open("rb") as src, gzip.open(path, "wb") as dst:
            shutil.copyfileobj(src, dst)
    else:
        path = write_log(tmp_path / f"run{suffix}", synthetic.messages)
    log = read_bus_log(path)
    assert log.accepted_by_message == synthetic.written
    assert [c.value for c in log.state_changes] == [0, 1, 2, 3]


def test_a_bad_crc_is_rejected_and_counted(tmp_path):
    syn = synthetic_frames(100, corrupt=[("TORQUE_CMD", 30), ("FORCE_MEAS", 50)])
    log = read_bus_log(write_log(tmp_path / "bad.blf", syn.messages))
    assert log.frames_by_message["TORQUE_CMD"] == 100
    assert log.accepted_by_message["TORQUE_CMD"] == 99
    assert log.rejected_by_message == {"TORQUE_CMD": {"WRONG_CRC": 1},
                                       "FORCE_MEAS": {"WRONG_CRC": 1}}
    assert log.rejects_by_status == {"WRONG_CRC": 2} and log.e2e_rejects == 2
    t, cycle = log.series("TORQUE_CMD", "cycle")
    assert 30 not in cycle and len(cycle) == 99


def test_a_repeated_frame_and_foreign_frames(tmp_path):
    syn = synthetic_frames(20)
    msgs = list(syn.messages)
    sync = next(i for i, m in enumerate(msgs) if m.arbitration_id == 0x080 and i > 10)
    dup = msgs[sync]
    msgs.insert(sync + 1, can.Message(timestamp=dup.timestamp + 1e-6, data=dup.data, dlc=dup.dlc,
                                      arbitration_id=dup.arbitration_id, is_extended_id=False))
    msgs.insert(5, can.Message(timestamp=msgs[4].timestamp + 1e-6, arbitration_id=0x7FF,
                               is_extended_id=False, data=b"\x01\x02", dlc=2))
    msgs.insert(6, can.Message(timestamp=msgs[4].timestamp + 2e-6, arbitration_id=0x1234567,
                               is_extended_id=True, data=b"\x00" * 8, dlc=8))
    log = read_bus_log(write_log(tmp_path / "dup.asc", msgs))
    assert log.rejected_by_message == {"SYNC": {"REPEATED": 1}}
    assert log.frames_by_message["SYNC"] == 21 and log.accepted_by_message["SYNC"] == 20
    assert log.unknown_ids == {0x7FF: 1}
    assert log.other_frames == 1


def test_missing_file(tmp_path):
    with pytest.raises(LogFileNotFound, match="not found"):
        read_bus_log(tmp_path / "nope.blf")
    with pytest.raises(FileNotFoundError):   # also an ordinary FileNotFoundError
        read_bus_log(tmp_path / "no-such-dir" / "run.asc")


def test_unknown_format_lists_the_supported_suffixes(tmp_path):
    path = tmp_path / "run.pcap"
    path.write_bytes(b"\0" * 16)
    with pytest.raises(UnsupportedLogFormat) as err:
        read_bus_log(path)
    for suffix in (".asc", ".blf", ".log", ".csv", ".trc"):
        assert suffix in str(err.value)
    assert set(supported_suffixes()) >= {".asc", ".blf", ".log", ".csv", ".trc"}


def test_a_log_without_drive_frames(tmp_path):
    proto = Protocol()
    msgs = []
    for k in range(10):
        m = proto.encode("SYNC", {"cycle": k})
        m.timestamp = T_ABS0 + k * 1e-3
        msgs.append(m)
    path = write_log(tmp_path / "plant_only.asc", msgs)
    with pytest.raises(NoDriveFrames, match="no frame sent by the drive"):
        read_bus_log(path)
    log = read_bus_log(path, require_drive_frames=False)
    assert log.accepted_by_message == {"SYNC": 10}
    empty = write_log(tmp_path / "empty.blf", [])
    with pytest.raises(NoDriveFrames):
        read_bus_log(empty)


def _copies(messages: list[can.Message]) -> list[can.Message]:
    return [can.Message(timestamp=m.timestamp, arbitration_id=m.arbitration_id,
                        is_extended_id=False, dlc=m.dlc, data=m.data, is_rx=m.is_rx)
            for m in messages]


@pytest.mark.parametrize("stamp", [math.nan, math.inf, -math.inf, 1e30])
def test_a_frame_without_a_usable_timestamp_is_refused(tmp_path, synthetic, stamp):
    """A NaN, infinite or absurd stamp would give a log of duration 0 and NaN segment times;
    it is refused naming the frame and what a stamp must be (first frame or any later one)."""
    msgs = _copies(synthetic.messages[:400])
    msgs[0].timestamp = stamp
    path = write_log(tmp_path / "stamps.log", msgs)           # candump text: "(nan) ..."
    with pytest.raises(BusLogError, match=r"stamps.log: frame 1 has the timestamp .*finite"):
        read_bus_log(path)
    msgs[0].timestamp = synthetic.messages[0].timestamp
    msgs[100].timestamp = stamp
    with pytest.raises(BusLogError, match=r"run: frame 101 has the timestamp"):
        decode_messages(msgs, source="run")
    msgs[100].timestamp = synthetic.messages[100].timestamp   # the same frames, stamped
    assert decode_messages(msgs).duration_s == pytest.approx(
        synthetic.messages[399].timestamp - synthetic.messages[0].timestamp)


def test_state_names_come_from_the_dbc():
    db = load_database()
    signal = db.get_message_by_name("DRIVE_STATUS").get_signal_by_name("drive_state")
    assert drive_state_names(db) == {int(k): str(v) for k, v in signal.choices.items()}


def test_fault_names_from_the_fault_table(tmp_path):
    table_file = tmp_path / "faults.toml"
    table_file.write_text('[[fault]]\nbit = 0\nname = "ALPHA"\nmeaning = "a"\ncheck = "x"\n'
                          '[[fault]]\nbit = 2\nname = "BETA_2"\nmeaning = "b"\ncheck = "y"\n')
    table = fault_bit_names(table_file)
    assert table == {1: "ALPHA", 4: "BETA_2"}
    assert fault_names(0b111, table) == ("ALPHA", "BIT1", "BETA_2")
    assert fault_names(0, table) == ()
    assert fault_bit_names(tmp_path / "missing.toml") == {}


def test_the_real_fault_table_names_what_the_drive_sets():
    """Every HDC_FAULT_ the drive sources use is named by the table, with the same mask."""
    import re
    repo = Path(__file__).resolve().parents[2]
    used = set()
    for src in (repo / "firmware").rglob("*.c"):
        used |= set(re.findall(r"\bHDC_FAULT_([A-Z0-9_]+)\b", src.read_text()))
    names = set(fault_bit_names().values())
    assert used and used <= names, f"faults set by the firmware but not in faults.toml: {used - names}"


def test_the_bench_log(bench_run):
    """A real run: every frame the bench logged is counted under its message, none rejected."""
    log = read_bus_log(bench_run.log_path)
    db = load_database()
    want = Counter(db.get_message_by_frame_id(f.msg.arbitration_id).name
                   for f in bench_run.record.frames)
    assert log.frames_by_message == dict(want)
    assert log.e2e_rejects == 0
    names = drive_state_names(db)
    running = 2
    assert names[running] in log.states_seen
    assert log.state_changes[-1].value != running   # the bench disables the drive at the end


def test_two_recordings_of_one_run_align_on_the_running_edge(synthetic):
    """Recordings started at different moments (here: 120 frames later) put every sample at
    the same task time once aligned to RUNNING: what `compare` and `plotlog` show."""
    full = decode_messages(synthetic.messages).aligned_to_running()
    late = decode_messages(synthetic.messages[120:]).aligned_to_running()
    assert full.running_since() == 0.0 and late.running_since() == 0.0
    ta, tb = full.series("FORCE_MEAS", "fy").t, late.series("FORCE_MEAS", "fy").t
    np.testing.assert_allclose(ta[-len(tb):], tb, atol=1e-9)
    assert full.t_origin > late.t_origin > 0.0
    assert full.t_end == pytest.approx(late.t_end)
    unaligned = decode_messages(synthetic.messages)
    assert unaligned.t_origin == 0.0 and unaligned.t_end == unaligned.duration_s
