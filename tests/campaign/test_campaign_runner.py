"""The campaign runner on a real dask LocalCluster: the same rows as a serial run, complete
after a worker is killed, resumed without recomputing, and a sample that raises recorded."""
from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from hil.campaign.runner import run_campaign
from hil.campaign.sample import run_sample
from hil.campaign.store import ResultStore
from tests.campaign.campaign_files import campaign_file, comparable

ROOT = Path(__file__).resolve().parents[2]


def _rows(campaign, out: Path) -> list[dict]:
    return ResultStore(out / campaign.name, campaign).table().to_pylist()


def _same(a: dict, b: dict) -> bool:
    def eq(x, y):
        return (isinstance(x, float) and isinstance(y, float) and math.isnan(x) and math.isnan(y)) or x == y
    return a.keys() == b.keys() and all(eq(a[k], b[k]) for k in a)


@pytest.fixture(scope="module")
def campaign20(tmp_path_factory):
    return campaign_file(tmp_path_factory.mktemp("c20"), "c20", 20)


@pytest.fixture(scope="module")
def serial20(campaign20):
    return [comparable(run_sample(campaign20, i)) for i in range(20)]


def test_a_local_cluster_gives_the_serial_rows(tmp_path, campaign20, serial20):
    run = run_campaign(campaign20, tmp_path, workers=2, show_progress=False)
    assert (run.computed, run.skipped, run.failed_to_run, run.workers) == (20, 0, 0, 2)
    rows = [comparable(r) for r in _rows(campaign20, tmp_path)]
    assert [r["sample_id"] for r in rows] == list(range(20))
    assert all(_same(a, b) for a, b in zip(rows, serial20))
    # the samples differ from one another (the draws are not all the same plant)
    assert len({r["in.arm.m2"] for r in rows}) == 20


def test_a_worker_killed_mid_campaign_still_gives_every_row(tmp_path, campaign20, serial20):
    killed: list[int] = []

    def kill_one(client) -> None:
        pids = client.run(os.getpid)
        victim = sorted(pids.values())[0]

        def later() -> None:   # once the samples are running on it
            deadline = time.monotonic() + 120
            while time.monotonic() < deadline:
                busy = client.processing()
                if any(busy.values()):
                    break
                time.sleep(0.05)
            time.sleep(0.5)
            os.kill(victim, signal.SIGTERM)
            killed.append(victim)
        threading.Thread(target=later, daemon=True).start()

    run = run_campaign(campaign20, tmp_path, workers=2, show_progress=False, on_client=kill_one)
    assert killed, "no worker was killed: the test did not test anything"
    with pytest.raises(ProcessLookupError):
        os.kill(killed[0], 0)
    rows = [comparable(r) for r in _rows(campaign20, tmp_path)]
    assert run.computed == 20 and [r["sample_id"] for r in rows] == list(range(20))
    assert all(r["status"] == "ok" for r in rows)
    assert all(_same(a, b) for a, b in zip(rows, serial20))


def test_an_interrupted_campaign_resumes_without_recomputing(tmp_path):
    campaign = campaign_file(tmp_path, "resume", 30)
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen([sys.executable, "-m", "hil.campaign", "run", str(campaign.source),
                             "--out", str(tmp_path), "--workers", "2"], cwd=ROOT, env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    results = tmp_path / "resume" / "results"
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline and not list(results.glob("part-*.parquet")):
        assert proc.poll() is None, "the campaign ended before it could be interrupted"
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)    # a lost machine: no chance to clean up
    proc.wait()
    before = {p.name: p.read_bytes() for p in results.glob("part-*.parquet")}
    done = ResultStore(tmp_path / "resume", campaign).done_ids()
    assert 0 < len(done) < 30, f"interrupted with {len(done)} of 30 done: not mid-campaign"

    run = run_campaign(campaign, tmp_path, workers=2, show_progress=False)
    assert (run.skipped, run.computed) == (len(done), 30 - len(done))
    rows = _rows(campaign, tmp_path)
    assert [r["sample_id"] for r in rows] == list(range(30))
    for name, data in before.items():   # what was done is kept as it was
        assert (results / name).read_bytes() == data
    again = run_campaign(campaign, tmp_path, workers=1, show_progress=False)
    assert again.computed == 0 and again.skipped == 30


def test_a_sample_that_raises_is_recorded_and_the_others_complete(tmp_path):
    # rho1 below the drive's range for some draws: the drive's own check refuses the write
    campaign = campaign_file(tmp_path, "raises", 12, extra="""
[[vary]]
name = "param.rho1"
uniform = [-400.0, 400.0]
""")
    run = run_campaign(campaign, tmp_path, workers=2, show_progress=False)
    rows = _rows(campaign, tmp_path)
    assert len(rows) == 12 and run.computed == 12
    bad = [r for r in rows if r["in.param.rho1"] < 0]
    good = [r for r in rows if r["in.param.rho1"] > 0]
    assert bad and good, "the draws did not give both kinds of sample"
    for r in bad:
        assert r["status"] == "failed" and not r["passed"]
        assert "refuses param.rho1" in r["error"] and "out of range" in r["error"]
        assert math.isnan(r["m.force.rms_error_N"])
    assert all(r["status"] == "ok" and r["stop_reason"] == "completed" for r in good)
    assert run.failed_to_run == len(bad)
