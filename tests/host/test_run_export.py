"""The decoded export of a run (host.run_export, the console's `export`): each file opened
with its own reader library (numpy for CSV, asammdf for MF4, mcap for MCAP) holds the run's
signals by their protocol/signals.toml names and units, on the drive's clock."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from host.bus_log import read_bus_log
from host.run_export import ExportRefused, export_groups, write_export
from host.run_summary import Arm, task_signals
from protocol import signals

JOINT_S, TASK_S, RUN_S = 1e-3, 1e-2, 0.6


@pytest.fixture(scope="module")
def run(bench_run):
    """The bench's 0.6 s run as `plotlog` reads it, and its task geometry."""
    log = read_bus_log(bench_run.log_path, joint_period_s=JOINT_S).task_run(TASK_S)
    sc = bench_run.scenario
    return log, {"surface": sc.surface, "arm": Arm(sc.arm.l1, sc.arm.l2)}


def test_groups_are_on_the_drive_clock_with_the_tables_names(run):
    log, geo = run
    groups = {g.name: g for g in export_groups(log, **geo)}
    for g in groups.values():
        assert np.allclose(g.t, np.round(g.t / JOINT_S) * JOINT_S, rtol=0, atol=1e-12)
        assert g.t[0] >= 0 and np.all(np.diff(g.t) > 0), g.name
        for c in g.channels:
            assert signals.unit(c.name) == c.unit and len(c.y) == len(g.t)
    assert np.allclose(groups["FORCE_MEAS"].t, np.arange(60) * TASK_S)
    assert np.allclose(groups["JOINT1_MEAS"].t, np.arange(600) * JOINT_S)
    names = [c.name for g in groups.values() for c in g.channels]
    assert len(names) == len(set(names)), "one column per name"
    assert {"force_normal", "force_desired", "velocity_tangential", "velocity_desired",
            "tau1", "tau2", "q1", "qd2", "drive_state"} <= set(names)


def test_csv_has_units_in_its_header_and_a_row_per_joint_cycle(run, tmp_path: Path):
    log, geo = run
    path = tmp_path / "run.csv"
    write_export(log, path, **geo)
    header = path.read_text().splitlines()[0].split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1)
    assert header[0] == "t [s]" and data.shape == (600, len(header))
    for cell in header:
        name, _, unit = cell.partition(" [")
        assert signals.column(name) == cell, cell      # the table's name and unit
    col = {cell.partition(" [")[0]: data[:, i] for i, cell in enumerate(header)}
    assert np.allclose(col["t"], np.arange(600) * JOINT_S)
    assert np.all(np.isfinite(data)), "every cell a number"
    f_d = col["force_desired"]
    assert f_d[100] == 10.0 and f_d[300] == 20.0            # the task's step at 0.2 s
    # the force at the task samples is the one run_summary measures, held in between
    sig = task_signals(log, **geo)
    assert np.allclose(col["force_normal"][::10], sig.force, atol=1e-9)
    assert np.all(col["force_normal"][1:10] == col["force_normal"][0])


def test_mf4_opens_in_asammdf_with_units_and_the_drive_clock(run, tmp_path: Path):
    from asammdf import MDF
    log, geo = run
    path = tmp_path / "run.mf4"
    write_export(log, path, **geo)
    groups = {c.name: (g, c) for g in export_groups(log, **geo) for c in g.channels}
    with MDF(path) as mdf:
        assert "drive RUNNING" in mdf.header.comment
        for name, (group, channel) in groups.items():
            got = mdf.get(name)
            assert got.unit == signals.unit(name), name
            np.testing.assert_allclose(got.timestamps, group.t, atol=1e-12, err_msg=name)
            np.testing.assert_allclose(got.samples, channel.y, err_msg=name)
        fd = mdf.get("force_desired")
    assert fd.samples[np.searchsorted(fd.timestamps, 0.3)] == 20.0


def test_mcap_opens_with_the_mcap_reader_with_units_and_the_drive_clock(run, tmp_path: Path):
    from mcap.reader import make_reader
    log, geo = run
    path = tmp_path / "run.mcap"
    write_export(log, path, **geo)
    groups = {g.name: g for g in export_groups(log, **geo)}
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        topics = {ch.topic: ch for ch in summary.channels.values()}
        assert set(topics) == {f"/hdc/{n}" for n in groups}
        for ch in topics.values():
            schema = json.loads(summary.schemas[ch.schema_id].data)
            for name, prop in schema["properties"].items():
                assert prop["unit"] == signals.unit(name) == ch.metadata[name]
        force: list[tuple[int, dict]] = []
        last = -1
        for schema, channel, message in reader.iter_messages():
            assert message.log_time >= last          # in time order, as players want it
            last = message.log_time
            if channel.topic == "/hdc/task_frame_force":
                force.append((message.log_time, json.loads(message.data)))
        meta = {m.name: m.metadata for m in reader.iter_metadata()}
    assert [ns for ns, _ in force] == [k * 10_000_000 for k in range(60)]
    want = groups["task_frame_force"].channels[0].y
    assert [row["force_normal"] for _, row in force] == pytest.approx(list(want))
    assert "drive RUNNING" in meta["hdc_run"]["time_base"]


def test_what_cannot_be_exported_is_refused_with_what_to_do(run, bench_run, tmp_path: Path):
    log, geo = run
    with pytest.raises(ExportRefused, match=r"\.csv, \.mf4, \.mcap"):
        write_export(log, tmp_path / "run.xlsx", **geo)
    with pytest.raises(ExportRefused, match="mkdir -p"):
        write_export(log, tmp_path / "no" / "run.csv", **geo)
    wall_clock = read_bus_log(bench_run.log_path)          # not on the drive's clock
    with pytest.raises(ExportRefused, match="drive's clock"):
        write_export(wall_clock, tmp_path / "run.csv", **geo)
    assert not list(tmp_path.iterdir()), "nothing written"
