"""Every log format python-can writes and reads back (.blf .asc .log .trc .csv .mf4), written
the way `record` writes it (host.recorder.LogRecorder: python-can's can.Logger) from the frames
of a real loopback-bench run and read back the way `plotlog` reads it (host.bus_log: python-
can's can.LogReader): the decoded run is the run's own frames decoded, signal for signal,
sample for sample. The console does the same in tests/console/test_log_formats.py."""
from __future__ import annotations

from pathlib import Path

import can
import numpy as np
import pytest

from host.bus_log import decode_messages, read_bus_log
from host.recorder import LogRecorder

FORMATS = (".blf", ".asc", ".log", ".trc", ".csv", ".mf4")
JOINT_S, TASK_S = 1e-3, 1e-2


def _source(bench_run) -> list[can.Message]:
    """The bench's frames as the console's bus hands them over: absolute stamps (the run's
    simulated time after a Unix time, as a live bus stamps them), the channel, direction."""
    t0 = 1.79e9
    return [can.Message(timestamp=t0 + f.timestamp, arbitration_id=f.msg.arbitration_id,
                        is_extended_id=False, dlc=f.msg.dlc, data=bytes(f.msg.data),
                        channel="vcan0", is_rx=f.direction == "rx")
            for f in bench_run.record.frames]


@pytest.mark.parametrize("suffix", FORMATS)
def test_a_recording_reads_back_as_the_run_it_recorded(suffix, bench_run, tmp_path: Path):
    source = _source(bench_run)
    rec = LogRecorder(tmp_path / f"run{suffix}")
    for msg in source:
        rec.write(msg)
    assert rec.stop() > 0 and rec.frames == len(source)

    back = list(can.LogReader(rec.path))
    assert len(back) == len(source)
    assert [(m.arbitration_id, bytes(m.data)) for m in back] == \
        [(m.arbitration_id, bytes(m.data)) for m in source], "every frame, in bus order"

    want = decode_messages(source, joint_period_s=JOINT_S).task_run(TASK_S)
    got = read_bus_log(rec.path, joint_period_s=JOINT_S).task_run(TASK_S)
    assert got.duration_s == pytest.approx(want.duration_s) == pytest.approx(0.6)
    assert got.frames_total == want.frames_total and got.e2e_rejects == 0
    assert [(c.t, c.name) for c in got.state_changes] == \
        [(c.t, c.name) for c in want.state_changes]
    compared = 0
    for message, by_signal in want.signals.items():
        for name, series in by_signal.items():
            other = got.series(message, name)
            np.testing.assert_array_equal(other.t, series.t, err_msg=f"{message}.{name} t")
            np.testing.assert_array_equal(other.y, series.y, err_msg=f"{message}.{name}")
            compared += len(series) > 0
    assert compared >= 15, "the run's signals were there to compare"
    # the drive clock: a force sample every task period from t = 0, the task's 0.2 s step
    t, fy = got.series("FORCE_MEAS", "fy")
    assert np.allclose(t, np.arange(60) * TASK_S, atol=1e-5)
    ts, fd = got.series("TASK_SETPOINT", "f_d")
    assert fd[np.searchsorted(ts, 0.1)] == 10.0 and fd[np.searchsorted(ts, 0.3)] == 20.0


def test_the_mf4_recording_opens_in_asammdf_with_every_frame(bench_run, tmp_path: Path):
    """MDF4 as asammdf (and its GUI) reads it: the bus-logging channel group of ASAM MDF."""
    from asammdf import MDF
    source = _source(bench_run)
    rec = LogRecorder(tmp_path / "run.mf4")
    for msg in source:
        rec.write(msg)
    rec.stop()
    with MDF(rec.path) as mdf:
        ids = mdf.get("CAN_DataFrame.ID").samples
        stamps = mdf.get("CAN_DataFrame.ID").timestamps
    assert len(ids) == len(source)
    assert [int(i) for i in ids[:7]] == [m.arbitration_id for m in source[:7]]
    assert np.all(np.diff(stamps) >= 0)
