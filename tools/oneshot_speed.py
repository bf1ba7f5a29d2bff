#!/usr/bin/env python3
"""How long a one-shot console call takes: `hdcon -i loopback get rho1`, N times, each a new
process (start-up, the loopback bench's drive and plant, the answer, shut-down).

    .venv/bin/python tools/oneshot_speed.py [-n 10]

Prints the wall-clock times (median, fastest, slowest). A figure of this machine as it is
(loaded or not), for people and for the README (tools/readme_figures.py --oneshot writes it
there); no test asserts on it."""
from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
HDCON = Path(sys.executable).parent / "hdcon"
COMMAND = ("get", "rho1")


@dataclass(frozen=True)
class OneShotSpeed:
    runs: int
    median_s: float
    fastest_s: float
    slowest_s: float

    def text(self) -> str:
        return (f"`hdcon -i loopback {' '.join(COMMAND)}`, {self.runs} runs: median "
                f"{self.median_s:.2f} s (fastest {self.fastest_s:.2f} s, slowest "
                f"{self.slowest_s:.2f} s)")


def measure(runs: int = 10) -> OneShotSpeed:
    times = []
    with tempfile.TemporaryDirectory() as tmp:
        store = Path(tmp) / "store.bin"
        for _ in range(runs):
            t0 = time.perf_counter()
            r = subprocess.run([str(HDCON), "-i", "loopback", "--store", str(store), *COMMAND],
                               cwd=REPO, capture_output=True, text=True, timeout=120)
            times.append(time.perf_counter() - t0)
            if r.returncode != 0 or not r.stdout.startswith("rho1 = "):
                raise RuntimeError(f"hdcon failed ({r.returncode}): {r.stdout}{r.stderr}")
    return OneShotSpeed(runs, statistics.median(times), min(times), max(times))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-n", "--runs", type=int, default=10, help="calls to time (default 10)")
    args = ap.parse_args(argv)
    print(measure(args.runs).text())
    return 0


if __name__ == "__main__":
    sys.exit(main())
