"""Campaign throughput: runs per hour with 1 and with 2 worker processes, side by side in one
run, each worker warmed up first (imports, the plant's compiled kernel) so the figure is the
steady rate a long campaign sees. Printed by `make bench`; never asserted."""
from __future__ import annotations

import time

from distributed import Client, wait

from hil.campaign.runner import local_cluster
from hil.campaign.sample import run_sample
from hil.campaign.spec import Campaign


def runs_per_hour(campaign: Campaign, workers: int, samples: int) -> float:
    with local_cluster(workers) as cluster, Client(cluster) as client:
        client.run(run_sample, campaign, 0)          # warm every worker
        ids = list(range(min(samples, campaign.total_samples)))
        started = time.perf_counter()
        futures = client.map(run_sample, [campaign] * len(ids), ids, pure=False)
        wait(futures)
        wall = time.perf_counter() - started
        bad = [f for f in futures if f.status != "finished"]
        if bad:
            raise RuntimeError(f"{len(bad)} throughput samples did not finish: {bad[0].exception()}")
    return 3600.0 * len(ids) / wall


def throughput_lines(campaign: Campaign, samples: int = 60) -> list[str]:
    one = runs_per_hour(campaign, 1, samples)
    two = runs_per_hour(campaign, 2, samples)
    return [f"campaign throughput ({campaign.name}, {samples} samples each, LocalCluster):",
            f"  1 worker process   {one:9,.0f} runs/hour",
            f"  2 worker processes {two:9,.0f} runs/hour  (x{two / one:.2f} of one worker)"]
