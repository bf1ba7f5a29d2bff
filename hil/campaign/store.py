"""A campaign's results: a Parquet dataset (pyarrow), one file per batch of rows, written as
the rows come in, so an interrupted campaign keeps everything it finished and resumes from it.

    <out>/<name>/campaign.json       what produced the results (the campaign and scenario
                                     files' contents, hashed): a changed campaign is refused
    <out>/<name>/results/part-*.parquet

A part file appears whole or not at all (written beside, then renamed)."""
from __future__ import annotations

import hashlib
import json
import os
import uuid
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.parquet as pq

from hil.campaign.sample import METRIC_COLUMNS
from hil.campaign.spec import Campaign

FIXED_COLUMNS: tuple[tuple[str, pa.DataType], ...] = (
    ("sample_id", pa.int64()), ("grid_index", pa.int64()), ("replicate", pa.int64()),
    ("status", pa.string()), ("error", pa.string()), ("passed", pa.bool_()),
    ("violations", pa.string()), ("stop_reason", pa.string()), ("wire_injected", pa.int64()),
)
TAIL_COLUMNS: tuple[tuple[str, pa.DataType], ...] = (("wall_s", pa.float64()),
                                                      ("worker", pa.string()))


class StoreError(RuntimeError):
    """The results directory cannot be used for this campaign; the message says what to do."""


def schema(campaign: Campaign) -> pa.Schema:
    inputs = [(f"in.{i.name}", pa.float64()) for i in campaign.inputs]
    metrics = [(f"m.{m}", pa.float64()) for m in METRIC_COLUMNS]
    return pa.schema(list(FIXED_COLUMNS) + inputs + metrics + list(TAIL_COLUMNS))


def fingerprint(campaign: Campaign) -> dict[str, Any]:
    """What the results depend on: the campaign file and the scenario file, byte for byte."""
    def digest(p: Path) -> str:
        return hashlib.sha256(p.read_bytes()).hexdigest()
    return {"campaign": campaign.name, "campaign_file": str(campaign.source),
            "campaign_sha256": digest(campaign.source), "scenario_file": str(campaign.scenario),
            "scenario_sha256": digest(campaign.scenario), "samples": campaign.total_samples}


class ResultStore:
    def __init__(self, root: Path, campaign: Campaign, *, fresh: bool = False) -> None:
        self.root = Path(root)
        self.campaign = campaign
        self.results = self.root / "results"
        self.schema = schema(campaign)
        self._parts = 0
        mark = self.root / "campaign.json"
        want = fingerprint(campaign)
        if fresh and self.results.exists():
            for f in self.results.glob("*.parquet"):
                f.unlink()
        if mark.exists() and any(self.results.glob("*.parquet")):
            have = json.loads(mark.read_text())
            changed = [k for k in ("campaign_sha256", "scenario_sha256") if have.get(k) != want[k]]
            if changed:
                raise StoreError(
                    f"{self.root} holds results of a different {changed[0].split('_')[0]} file "
                    f"than {campaign.source.name}: give another --out, or --fresh to discard them")
        self.results.mkdir(parents=True, exist_ok=True)
        mark.write_text(json.dumps(want, indent=2) + "\n")

    def done_ids(self) -> set[int]:
        """Samples with a row (passed, failed bounds or failed to run): not run again."""
        files = sorted(self.results.glob("*.parquet"))
        done: set[int] = set()
        for f in files:
            done.update(pq.read_table(f, columns=["sample_id"]).column("sample_id").to_pylist())
        return done

    def write(self, rows: Iterable[dict[str, Any]]) -> Path | None:
        rows = list(rows)
        if not rows:
            return None
        table = pa.Table.from_pylist(rows, schema=self.schema)
        self._parts += 1
        name = f"part-{os.getpid()}-{self._parts:06d}-{uuid.uuid4().hex[:8]}.parquet"
        tmp = self.results / f".{name}.tmp"
        pq.write_table(table, tmp)
        os.replace(tmp, self.results / name)
        return self.results / name

    def table(self) -> pa.Table:
        """Every row, one per sample (the first written wins), sorted by sample id."""
        files = sorted(self.results.glob("*.parquet"))
        if not files:
            return self.schema.empty_table()
        table = pa.concat_tables([pq.read_table(f, schema=self.schema) for f in files])
        ids = table.column("sample_id").to_pylist()
        first: dict[int, int] = {}
        for row, sid in enumerate(ids):
            first.setdefault(sid, row)
        keep = sorted(first.values(), key=lambda r: ids[r])
        return table.take(pa.array(keep, type=pa.int64()))
