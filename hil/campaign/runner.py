"""Run a campaign's samples on dask.distributed and store each row as it comes in.

No scheduler given: a LocalCluster with one single-threaded worker process per core (the
lockstep run is CPU-bound Python; threads would share one interpreter lock). With
`scheduler="tcp://HOST:8786"` the samples go to that cluster (`dask scheduler` on one
machine, `dask worker tcp://HOST:8786 --nthreads 1` on each, with this repository and its
venv on every worker). dask reschedules the samples of a worker that dies; a sample whose
workers keep dying is recorded as failed (KilledWorker), never lost."""
from __future__ import annotations

import logging
import os
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from distributed import Client, LocalCluster, as_completed, progress

from hil.campaign.sample import METRIC_COLUMNS, run_sample
from hil.campaign.spec import Campaign
from hil.campaign.store import ResultStore

FLUSH_ROWS = 25        # rows per Parquet part file at most ...
FLUSH_SECONDS = 2.0    # ... and at least this often while rows come in


@dataclass(frozen=True)
class CampaignRun:
    """What one invocation did (the dataset holds the rows)."""

    total: int           # samples in the campaign
    skipped: int         # already in the results (resumed)
    computed: int        # run now
    failed_to_run: int   # of those, recorded as failed
    wall_s: float
    workers: int

    @property
    def runs_per_hour(self) -> float:
        return 3600.0 * self.computed / self.wall_s if self.wall_s > 0 else 0.0


def failed_row(campaign: Campaign, sample_id: int, error: str) -> dict[str, Any]:
    """The row of a sample that never returned one (its workers died, or it was lost)."""
    plan = campaign.plan(sample_id)
    row: dict[str, Any] = {"sample_id": sample_id, "grid_index": plan.grid_index,
                           "replicate": plan.replicate, "status": "failed", "error": error,
                           "passed": False, "violations": "", "stop_reason": "",
                           "wire_injected": 0, "wall_s": float("nan"), "worker": ""}
    row.update({f"in.{i.name}": float("nan") for i in campaign.inputs})
    row.update({f"m.{m}": float("nan") for m in METRIC_COLUMNS})
    return row


def local_cluster(workers: int | None) -> LocalCluster:
    n = workers or len(os.sched_getaffinity(0))
    return LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                        dashboard_address=":0", silence_logs=logging.ERROR)


def run_campaign(campaign: Campaign, out: Path, *, scheduler: str | None = None,
                 workers: int | None = None, fresh: bool = False, limit: int | None = None,
                 show_progress: bool = True,
                 on_client: Callable[[Client], None] | None = None,
                 on_rows: Callable[[int, int], None] | None = None) -> CampaignRun:
    """Run the samples not yet in `out`/<name>/results (at most `limit` of them).
    show_progress: dask's progress bar (a terminal's); on_rows(done, todo) after each write
    (a plain progress line for logs). `on_client` is called with the client once the samples
    are submitted (tests use it to kill a worker mid-campaign)."""
    store = ResultStore(out / campaign.name, campaign, fresh=fresh)
    done = store.done_ids()
    todo = [i for i in range(campaign.total_samples) if i not in done]
    if limit is not None:
        todo = todo[:limit]
    started = time.perf_counter()
    if not todo:
        return CampaignRun(campaign.total_samples, len(done), 0, 0, 0.0, 0)
    cluster = None if scheduler else local_cluster(workers)
    failed = 0
    with Client(scheduler or cluster) as client:
        try:
            n_workers = len(client.scheduler_info(n_workers=-1)["workers"])
            futures = client.map(run_sample, [campaign] * len(todo), todo,
                                 key=[f"{campaign.name}-sample-{i}" for i in todo])
            by_key = {f.key: sid for f, sid in zip(futures, todo)}
            if on_client is not None:
                on_client(client)
            bar = None
            if show_progress:   # dask's own progress bar, beside the writer below
                bar = threading.Thread(target=progress, args=(futures,),
                                       kwargs={"notebook": False}, daemon=True)
                bar.start()
            rows: list[dict[str, Any]] = []
            written = 0
            last = time.monotonic()
            try:
                for fut in as_completed(futures):
                    sid = by_key[fut.key]
                    if fut.status == "finished":
                        row = fut.result()
                    else:   # the sample never returned: a KilledWorker or a lost task
                        exc = fut.exception()
                        row = failed_row(campaign, sid, f"{type(exc).__name__}: {exc}")
                    failed += row["status"] == "failed"
                    rows.append(row)
                    fut.release()
                    if len(rows) >= FLUSH_ROWS or time.monotonic() - last > FLUSH_SECONDS:
                        store.write(rows)
                        written += len(rows)
                        rows, last = [], time.monotonic()
                        if on_rows is not None:
                            on_rows(written, len(todo))
            finally:   # Ctrl-C included: what came in is kept
                store.write(rows)
            if on_rows is not None and rows:
                on_rows(written + len(rows), len(todo))
            if bar is not None:
                bar.join(timeout=5.0)
        finally:
            if cluster is not None:
                cluster.close()
    return CampaignRun(campaign.total_samples, len(done), len(todo), failed,
                       time.perf_counter() - started, n_workers)
