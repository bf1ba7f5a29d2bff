#!/usr/bin/env python3
"""Runs the firmware's libFuzzer harnesses (built by firmware/fuzz/fuzz.mk) and reports.

    run_fuzzers.py --build build/fuzz --seeds firmware/fuzz/corpus run --total-seconds 600 H...
    run_fuzzers.py ... run --seconds-each 20 H...      (CI)
    run_fuzzers.py ... merge H...                      (new coverage into the committed seeds)
    run_fuzzers.py ... coverage H... --report FILE...  (line coverage of a corpus replay)

`run` fuzzes each harness in turn on two corpus directories: build/<h>/corpus, which takes
the new entries, and the committed seeds, which are only read. It prints executions per
harness and in total, and exits 1 on any finding (a crash, sanitizer report, timeout or out
of memory: libFuzzer's exit status and its artifact under <build>/findings/<h>/, kept there).
Standard library only: CI runs it before any virtual environment exists.
"""
from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

# Longest input per harness: enough for a few hundred frames or a store image and its
# operations, short enough that one input stays well under a millisecond (uds_server: a
# signed image's TransferData and the requests around it; its runs take about a millisecond,
# most of it Ed25519).
MAX_LEN = {"drive_rx": 1024, "param_service": 512, "param_store": 2048, "unpack": 16,
           "uds_server": 4096}
TIMEOUT_S = 10        # one input taking longer is a finding (a hang)
RSS_LIMIT_MB = 2048
FINDING_PREFIXES = ("crash-", "leak-", "timeout-", "oom-")

_EXECUTED = re.compile(r"stat::number_of_executed_units:\s*(\d+)")
_NEW_UNITS = re.compile(r"stat::new_units_added:\s*(\d+)")
_COVERAGE = re.compile(r"cov: (\d+) ft: (\d+) corp: (\d+)/")


@dataclass(frozen=True)
class Outcome:
    harness: str
    seconds: float
    executions: int
    new_units: int
    coverage: str
    findings: tuple[Path, ...]
    exit_code: int

    @property
    def failed(self) -> bool:
        return self.exit_code != 0 or bool(self.findings)


def _findings(directory: Path, since: float) -> tuple[Path, ...]:
    if not directory.is_dir():
        return ()
    return tuple(sorted(p for p in directory.iterdir()
                        if p.name.startswith(FINDING_PREFIXES) and p.stat().st_mtime >= since))


def fuzz_one(build: Path, seeds: Path, harness: str, seconds: int) -> Outcome:
    corpus = build / "corpus" / harness
    findings = build / "findings" / harness
    seed_dir = seeds / harness
    corpus.mkdir(parents=True, exist_ok=True)
    findings.mkdir(parents=True, exist_ok=True)
    seed_dir.mkdir(parents=True, exist_ok=True)
    cmd = [str(build / f"fuzz_{harness}"), str(corpus), str(seed_dir),
           f"-max_total_time={seconds}", f"-max_len={MAX_LEN[harness]}",
           f"-timeout={TIMEOUT_S}", f"-rss_limit_mb={RSS_LIMIT_MB}",
           f"-artifact_prefix={findings}/", "-print_final_stats=1"]
    started = time.time()
    proc = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                          errors="replace")
    elapsed = time.time() - started
    log = proc.stdout
    (build / f"{harness}.log").write_text(log)
    executed = _EXECUTED.search(log)
    new_units = _NEW_UNITS.search(log)
    covs = _COVERAGE.findall(log)
    coverage = f"cov {covs[-1][0]} ft {covs[-1][1]} corpus {covs[-1][2]}" if covs else "-"
    found = _findings(findings, started - 1.0)
    if proc.returncode != 0 or found:
        # what the harness or the sanitizer said, for the CI log
        tail = [line for line in log.splitlines()
                if "SAFETY VIOLATION" in line or "ERROR:" in line or "runtime error" in line
                or line.startswith(("  drive:", "SUMMARY"))]
        print(f"--- {harness}: finding ---\n" + "\n".join(tail[:12]), flush=True)
    return Outcome(harness, elapsed, int(executed.group(1)) if executed else 0,
                   int(new_units.group(1)) if new_units else 0, coverage, found,
                   proc.returncode)


def run(args: argparse.Namespace) -> int:
    harnesses: list[str] = args.harnesses
    each = (args.seconds_each if args.seconds_each is not None
            else max(1, args.total_seconds // len(harnesses)))
    print(f"fuzzing {len(harnesses)} harnesses, {each} s each", flush=True)
    outcomes = []
    for h in harnesses:
        o = fuzz_one(args.build, args.seeds, h, each)
        outcomes.append(o)
        print(f"  {h:<14} {o.executions:>12,} executions in {o.seconds:6.1f} s "
              f"({o.executions / max(o.seconds, 1e-9):>9,.0f}/s), {o.new_units} new corpus "
              f"entries, {o.coverage}: {'FINDING' if o.failed else 'ok'}", flush=True)
    total = sum(o.executions for o in outcomes)
    print(f"  {'total':<14} {total:>12,} executions")
    failed = [o for o in outcomes if o.failed]
    for o in failed:
        where = ", ".join(str(p) for p in o.findings) or f"exit status {o.exit_code}"
        print(f"FINDING in {o.harness}: {where} (log {args.build / (o.harness + '.log')})")
    print(f"new corpus entries kept in {args.build / 'corpus'}/<harness>/ "
          "(make fuzz-merge takes those that add coverage into the committed seeds)")
    return 1 if failed else 0


def merge(args: argparse.Namespace) -> int:
    for h in args.harnesses:
        seed_dir = args.seeds / h
        corpus = args.build / "corpus" / h
        seed_dir.mkdir(parents=True, exist_ok=True)
        corpus.mkdir(parents=True, exist_ok=True)
        before = len(list(seed_dir.iterdir()))
        proc = subprocess.run([str(args.build / f"fuzz_{h}"), "-merge=1",
                               f"-max_len={MAX_LEN[h]}", str(seed_dir), str(corpus)],
                              stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                              errors="replace")
        if proc.returncode != 0:
            print(proc.stdout[-2000:])
            return 1
        print(f"  {h:<14} {before} -> {len(list(seed_dir.iterdir()))} seeds")
    return 0


_REPORT_LINE = re.compile(r"^(\S+)\s+(\d+)\s+(\d+)\s+([\d.]+)%\s+(\d+)\s+(\d+)\s+([\d.]+)%"
                          r"\s+(\d+)\s+(\d+)\s+([\d.]+)%")


def coverage(args: argparse.Namespace) -> int:
    cov = args.build / "cov"
    profiles = cov / "profiles"
    profiles.mkdir(parents=True, exist_ok=True)
    for old in profiles.glob("*.profraw"):
        old.unlink()
    binaries = []
    for h in args.harnesses:
        binary = cov / f"fuzz_{h}"
        binaries.append(str(binary))
        dirs = [d for d in (args.seeds / h, args.build / "corpus" / h) if d.is_dir()]
        env = dict(os.environ, LLVM_PROFILE_FILE=str(profiles / f"{h}-%p.profraw"))
        # -runs=0: each corpus input once, no mutations
        proc = subprocess.run([str(binary), "-runs=0", f"-max_len={MAX_LEN[h]}",
                               *map(str, dirs)], env=env, stdout=subprocess.PIPE,
                              stderr=subprocess.STDOUT, text=True, errors="replace")
        if proc.returncode != 0:
            print(proc.stdout[-3000:])
            print(f"coverage replay of {h} failed: a corpus input is a finding")
            return 1
    merged = cov / "merged.profdata"
    subprocess.run(["llvm-profdata", "merge", "-sparse", *map(str, profiles.glob("*.profraw")),
                    "-o", str(merged)], check=True)
    objects = [binaries[0]] + [a for b in binaries[1:] for a in ("-object", b)]
    report = subprocess.run(["llvm-cov", "report", *objects, f"-instr-profile={merged}",
                             *args.report], check=True, stdout=subprocess.PIPE, text=True).stdout
    print("line coverage of the corpus replay (goal >= 90 %):")
    for line in report.splitlines():
        m = _REPORT_LINE.match(line)
        if m and m.group(1) != "TOTAL":
            lines, missed, pct = int(m.group(8)), int(m.group(9)), float(m.group(10))
            print(f"  {m.group(1):<36} {pct:6.2f} % of {lines} lines ({missed} not run)")
    html = cov / "html"
    subprocess.run(["llvm-cov", "show", *objects, f"-instr-profile={merged}", "-format=html",
                    f"-output-dir={html}", *args.report], check=True,
                   stdout=subprocess.DEVNULL)
    print(f"  lines not run, per file: {html}/index.html")
    return 0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--build", type=Path, required=True, help="fuzz.mk's FUZZ_BUILD")
    ap.add_argument("--seeds", type=Path, required=True, help="the committed corpus root")
    sub = ap.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run", help="fuzz each harness")
    r.add_argument("harnesses", nargs="+")
    budget = r.add_mutually_exclusive_group(required=True)
    budget.add_argument("--total-seconds", type=int, help="split evenly over the harnesses")
    budget.add_argument("--seconds-each", type=int)
    m = sub.add_parser("merge", help="new coverage into the committed seeds")
    m.add_argument("harnesses", nargs="+")
    c = sub.add_parser("coverage", help="line coverage of a corpus replay")
    c.add_argument("harnesses", nargs="+")
    c.add_argument("--report", nargs="+", required=True, help="source files to report")
    args = ap.parse_args(argv)
    unknown = [h for h in args.harnesses if h not in MAX_LEN]
    if unknown:
        ap.error(f"unknown harness(es) {unknown}; known: {sorted(MAX_LEN)}")
    return {"run": run, "merge": merge, "coverage": coverage}[args.command](args)


if __name__ == "__main__":
    sys.exit(main())
