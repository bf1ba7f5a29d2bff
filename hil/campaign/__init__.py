"""Robustness and tuning campaigns: many seeded lockstep runs on dask.distributed (issue 13)."""
