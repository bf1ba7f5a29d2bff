"""A recorded run on the drive's clock (host.bus_log: joint_period_s, RunLog.task_run), the
recorder that writes it (host.recorder) and the bus budget of a set of rates (host.bus_rate)."""
from __future__ import annotations

import copy
import re
from pathlib import Path

import can
import numpy as np
import pytest

from host.bus_log import decode_messages, read_bus_log
from host.bus_rate import RateRefused, bus_rates, check_rates
from host.recorder import LogRecorder, RecordingRefused, check_log_path

from .conftest import synthetic_frames


def _stretched(messages: list[can.Message], factor: float) -> list[can.Message]:
    """The same frames as a bench `factor` times slower than real time would stamp them."""
    out = []
    for m in messages:
        m = copy.copy(m)
        m.timestamp = 1000.0 + (m.timestamp - 1000.0) * factor
        out.append(m)
    return out


def test_a_run_s_time_is_its_cycles_whatever_the_wall_clock() -> None:
    """The synthetic drive is RUNNING for cycles 100 .. 499: 0.4 s, 40 task samples, on a
    bench at real time and on one 3.7 times slower alike."""
    messages = synthetic_frames().messages
    runs = [decode_messages(_stretched(messages, f), joint_period_s=1e-3).task_run(0.01)
            for f in (1.0, 3.7)]
    for run in runs:
        assert run.duration_s == pytest.approx(0.4) and run.task_time
        assert [(c.name, c.t) for c in run.state_changes] == [("RUNNING", 0.0)]
        t = run.series("FORCE_MEAS", "fx").t
        assert len(t) == 40 and t[0] == pytest.approx(0.0, abs=1e-5)
        np.testing.assert_allclose(np.diff(t), 0.01, atol=1e-9)
        assert run.time_base == "drive cycles (SYNC) x 1 ms"
    np.testing.assert_array_equal(runs[0].series("FORCE_MEAS", "fx").t,
                                  runs[1].series("FORCE_MEAS", "fx").t)
    # the set-point in force at t = 0 is kept (the drive holds it)
    ts = runs[0].series("TASK_SETPOINT", "f_d").t
    assert ts[0] < 0.0 and len(ts) == 41
    # on the recorded timestamps the slow bench's run lasts 3.7 times longer
    wall = decode_messages(_stretched(messages, 3.7)).task_run(0.01)
    assert wall.duration_s == pytest.approx(1.48) and wall.time_base.startswith("recorded")


def test_a_log_that_starts_in_mid_run_has_no_gap_before_its_first_sync() -> None:
    messages = synthetic_frames().messages
    first_sync = next(i for i, m in enumerate(messages) if i > 1000 and m.arbitration_id == 0x080)
    log = decode_messages(messages[first_sync - 2:], joint_period_s=1e-3)
    assert log.duration_s < 0.6, "not counted from cycle 0"
    assert log.state_changes[0].t == 0.0


def test_the_recorder_writes_time_forwards_from_the_first_frame(tmp_path: Path) -> None:
    path = tmp_path / "r.asc"
    rec = LogRecorder(path)
    for stamp in (100.0, 99.5, 100.2, 100.1, 100.3):     # a host frame stamped late, first
        rec.write(can.Message(timestamp=stamp, arbitration_id=0x80, is_extended_id=False,
                              data=b"\x00\x00\x01\x00"))
    rec.stop()
    times = [float(x) for x in re.findall(r"^\s*(\d+\.\d+) 1 ", path.read_text(), re.M)]
    assert times == pytest.approx([0.0, 0.0, 0.2, 0.2, 0.3]) and rec.frames == 5


@pytest.mark.parametrize("name, says", [
    ("x.txt", "cannot record .txt files (python-can writes .txt as a printout"),
    ("x", "cannot record a file without a suffix"),
    ("nowhere/x.blf", "the folder"),
])
def test_recordings_that_could_not_be_read_back_are_refused(tmp_path: Path, name: str,
                                                            says: str) -> None:
    with pytest.raises(RecordingRefused, match=re.escape(says)):
        check_log_path(tmp_path / name)
    assert not (tmp_path / "nowhere").exists()
    assert check_log_path(tmp_path / "x.mf4") == tmp_path / "x.mf4"


def test_an_mf4_recording_reads_back_with_the_same_frames(tmp_path: Path) -> None:
    messages = synthetic_frames(200).messages
    rec = LogRecorder(tmp_path / "r.mf4")
    for m in messages:
        rec.write(m)
    rec.stop()
    a = read_bus_log(tmp_path / "r.mf4", joint_period_s=1e-3)
    b = decode_messages(messages, joint_period_s=1e-3)
    assert a.frames_by_message == b.frames_by_message
    np.testing.assert_array_equal(a.series("FORCE_MEAS", "fy").y, b.series("FORCE_MEAS", "fy").y)


def test_the_bus_budget_of_a_set_of_rates() -> None:
    assert check_rates(0.01, 10) == pytest.approx(0.5405)     # protocol/README.md: 54.05 %
    assert bus_rates().shortest_ts(10) == pytest.approx(5405 / 600_000)
    with pytest.raises(RateRefused, match=r"10000 Hz joint cycle: its frames would take 540\.5 %"):
        check_rates(0.001, 10)
    assert check_rates(0.01, 5) == pytest.approx((500 * 5 + 405) / 0.01 / 1e6)


def test_an_asc_log_with_unix_times_in_it_still_reads_on_the_drive_clock(tmp_path: Path) -> None:
    """What python-can's ASCWriter wrote for a frame stamped before the first (the recorder
    no longer passes it one): its Unix time among relative ones. On the drive's clock the
    stamps do not count, so the run reads as it ran."""
    messages = synthetic_frames(300).messages
    late_first = copy.copy(messages[1])
    late_first.timestamp += 0.5          # the first frame written is stamped 0.5 s late
    path = tmp_path / "broken.asc"
    with can.Logger(str(path)) as logger:
        for m in [late_first] + messages[2:]:
            logger.on_message_received(m)
    assert re.search(r"^\s*1000\.\d+ 1 ", path.read_text(), re.M), "written absolute"
    log = read_bus_log(path, joint_period_s=1e-3)
    assert log.duration_s == pytest.approx(0.300, abs=1e-4)     # 300 cycles, not 1000 s
