"""The follower as a real-time process: the bench (plant, force sensor, host) answering a
drive that keeps its own time, on any python-can bus.

    python -m hil.bench.follower --interface socketcan --channel can0 [--scenario FILE] \
        [--cpu 1] [--priority 70] [--report FILE] [--record FILE.npz]

It sets itself up (bus, plant, codec, preallocated record; one pass of every code path so that
nothing compiles or loads in the loop), then asks Linux for SCHED_FIFO, locked memory and one
CPU (each refusal is reported with its reason), freezes the heap and turns the garbage
collector off, and runs hil.bench.realtime.RealtimeBench: it waits on the bus socket (the
kernel wakes it when SYNC(k) arrives; no polling, no sleeping) and answers at once. At the end
it prints and writes (--report, JSON) the per-cycle figures: SYNC-to-answer latency
p50/p99/max, answers later than the deadline, SYNCs let go, plant lag, and the paper task's
metrics when the run completed."""
from __future__ import annotations

import argparse
import dataclasses
import json
import resource
import sys
from pathlib import Path
from typing import Any

import numpy as np

from hil.bench.realtime import BENCH_TAG, NeverRunning, RealtimeBench
from hil.bench.realtime_process import enter_realtime, freeze_heap, open_bus, tracked_objects
from hil.scenario import DEFAULT_SCENARIO, load_scenario_for


def _maxrss_kib() -> int:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m hil.bench.follower",
                                 description=__doc__.splitlines()[0])
    ap.add_argument("--interface", default="socketcan", help="python-can interface")
    ap.add_argument("--channel", default="can0")
    ap.add_argument("--port", type=int, default=None, help="udp_multicast: the UDP port")
    ap.add_argument("--scenario", type=Path, default=DEFAULT_SCENARIO)
    ap.add_argument("--duration", type=float, default=None,
                    help="task duration, s (default: the scenario's; a soak runs longer)")
    ap.add_argument("--rest-after", type=float, default=None,
                    help="from this time on, s, the tangential speed set-point is 0 (the force "
                    "held at rest): a soak that goes round the circle would wind the joints "
                    "past the wire's range (JOINTn_MEAS position) within seconds")
    ap.add_argument("--deadline-us", type=float, default=None,
                    help="the drive's deadline: a SYNC older than this is not answered "
                         "(default 80 %% of the joint period)")
    ap.add_argument("--joint-ratio", type=int, default=None,
                    help="joint cycles per task cycle (default: the scenario's)")
    ap.add_argument("--silence-s", type=float, default=1.0,
                    help="no frame for this long ends the run")
    ap.add_argument("--linger-cycles", type=int, default=5,
                    help="SYNCs still answered after the drive left RUNNING (a soak keeps its "
                    "timing figures going after a fault)")
    ap.add_argument("--timeout-s", type=float, default=600.0)
    ap.add_argument("--cpu", type=int, default=None, help="pin to this CPU")
    ap.add_argument("--priority", type=int, default=None, help="SCHED_FIFO priority (1-99)")
    ap.add_argument("--report", type=Path, default=None, help="figures and metrics, JSON")
    ap.add_argument("--record", type=Path, default=None, help="the signal record, NPZ")
    args = ap.parse_args(argv)

    scenario = load_scenario_for("python -m hil.bench.follower", args.scenario)
    if args.duration is not None:
        scenario = dataclasses.replace(scenario, task=dataclasses.replace(
            scenario.task, duration=args.duration))
    if args.rest_after is not None:
        steps = tuple(st for st in scenario.task.velocity_desired_steps if st[0] < args.rest_after)
        scenario = dataclasses.replace(scenario, task=dataclasses.replace(
            scenario.task, velocity_desired_steps=(*steps, (args.rest_after, 0.0))))
    if args.joint_ratio is not None:
        scenario = dataclasses.replace(scenario, controller=dataclasses.replace(
            scenario.controller, joint_ratio=args.joint_ratio))
    bus = open_bus(args.interface, args.channel, args.port)
    bench = RealtimeBench(scenario, bus,
                          answer_deadline_s=None if args.deadline_us is None
                          else args.deadline_us * 1e-6,
                          silence_timeout_s=args.silence_s, linger_cycles=args.linger_cycles,
                          own_tag=BENCH_TAG if args.interface == "udp_multicast" else None)
    bench.warm_up()
    grant = enter_realtime(priority=args.priority, cpu=args.cpu)
    freeze_heap(grant)
    objects0, rss0 = tracked_objects(), _maxrss_kib()
    print(f"follower: ready on {args.interface} {args.channel}; {grant.line()}",
          file=sys.stderr, flush=True)
    print("ready", flush=True)   # the orchestrator starts the drive on this line
    failure = None
    try:
        result = bench.run(timeout_s=args.timeout_s)
    except NeverRunning as e:
        result, failure = e.result, str(e)
    finally:
        bus.shutdown()
    report: dict[str, Any] = {"process": grant.as_dict(),
                              "joint_period_us": round(bench.tj * 1e6, 3)}
    if failure is not None:
        report["failed"] = failure
    if result is not None:
        from hil.experiments.metrics import run_metrics
        rec = result.record
        report.update(result.figures())
        report["stop_reason"] = rec.stop_reason
        report["cycles_recorded"] = int(rec.t.size)
        # what the loop left behind: objects the collector would have had to find, memory
        report["tracked_objects_growth"] = tracked_objects() - objects0
        report["maxrss_growth_kib"] = _maxrss_kib() - rss0
        if rec.stop_reason == "completed":   # a cut-short run has no step to judge
            metrics = run_metrics(rec)
            metrics["bus"]["load_pct"] = result.bus_load_pct   # frames are counted, not logged
            metrics["bus"]["frames"] = None
            report["metrics"] = metrics
        if args.record is not None:
            np.savez_compressed(args.record, **rec.arrays())
    text = json.dumps(report, indent=2) + "\n"
    if args.report is not None:
        args.report.write_text(text)
    print(f"follower: {report.get('stop_reason', failure)}; SYNC-to-answer "
          f"{report.get('answer_latency_us')}", file=sys.stderr)
    return 0 if failure is None else 1


if __name__ == "__main__":
    sys.exit(main())
