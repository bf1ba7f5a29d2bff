"""Robustness and tuning campaigns: many seeded lockstep runs of the paper task on
dask.distributed, results in a Parquet dataset, figures and a summary.

  python -m hil.campaign run hil/campaigns/paper_robustness.toml       (what `make campaign` runs)
  python -m hil.campaign run FILE --scheduler tcp://HOST:8786           (on a dask cluster)
  python -m hil.campaign report FILE                                    (figures and summary again)
  python -m hil.campaign replay FILE --sample ID                        (one sample, with figures)
  python -m hil.campaign throughput FILE                                (runs/hour, 1 and 2 workers)

A campaign that is interrupted (Ctrl-C, a lost machine) resumes when the same command runs
again: the samples already in <out>/<name>/results are skipped."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

PROG = "python -m hil.campaign"


def _campaign(path: Path, samples: int | None):  # type: ignore[no-untyped-def]
    import dataclasses

    from hil.campaign.spec import CampaignError, load_campaign
    try:
        c = load_campaign(path)
        return dataclasses.replace(c, samples=samples) if samples else c
    except CampaignError as e:
        print(f"{PROG}: {e}", file=sys.stderr)
        raise SystemExit(2) from None


def _shown(path: Path) -> str:
    """A path as a user would type it from here: relative when it is under this directory."""
    try:
        return str(path.resolve().relative_to(Path.cwd()))
    except ValueError:
        return str(path)


def _report(campaign, out: Path, elapsed_s: float | None = None) -> str:  # type: ignore[no-untyped-def]
    """Figures, summary.md and summary.json from the results so far; the summary's text."""
    from hil.campaign.figures import campaign_figures
    from hil.campaign.report import summary_facts, summary_markdown, write_summary
    from hil.campaign.store import ResultStore
    root = out / campaign.name
    table = ResultStore(root, campaign).table()
    if table.num_rows == 0:
        return f"no results yet in {root}/results: run `{PROG} run {campaign.source}` first"
    grid = [i.name for i in campaign.grid_inputs]
    figures = campaign_figures(table, campaign.name, root, bounds=campaign.bounds, grid=grid)
    facts = summary_facts(table, campaign.name, _shown(campaign.source), bounds=campaign.bounds,
                          grid=grid, elapsed_s=elapsed_s)
    md, js = write_summary(facts, root)
    return (summary_markdown(facts) + "\n" + f"figures: {', '.join(str(f) for f in figures)}"
            + f"\nsummary: {md}, {js}")


def _progress_lines():  # type: ignore[no-untyped-def]
    """A line per tenth of the samples, for a log or a pipe (no terminal bar there)."""
    import time
    started, shown = time.monotonic(), [-1]

    def show(done: int, todo: int) -> None:
        tenth = 10 * done // todo
        if tenth > shown[0]:
            shown[0] = tenth
            print(f"  {done}/{todo} samples done ({time.monotonic() - started:.0f} s)", flush=True)
    return show


def _run(args: argparse.Namespace) -> int:
    from hil.campaign.runner import run_campaign
    from hil.campaign.store import StoreError
    campaign = _campaign(args.file, args.samples)
    where = args.scheduler or f"a LocalCluster of {args.workers or 'one worker per core'}"
    print(f"{campaign.title}: {campaign.total_samples} samples on {where}; results in "
          f"{args.out / campaign.name}/results")
    try:
        tty = sys.stdout.isatty()
        run = run_campaign(campaign, args.out, scheduler=args.scheduler, workers=args.workers,
                           fresh=args.fresh, show_progress=tty,
                           on_rows=None if tty else _progress_lines())
    except StoreError as e:
        print(f"{PROG}: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"\n{PROG}: interrupted; what finished is in {args.out / campaign.name}/results. "
              "Run the same command again to resume.", file=sys.stderr)
        return 130
    except OSError as e:
        print(f"{PROG}: cannot reach the scheduler {args.scheduler}: {e}. Start one with "
              "`dask scheduler` and workers with `dask worker tcp://HOST:8786 --nthreads 1`",
              file=sys.stderr)
        return 2
    print(f"ran {run.computed} samples ({run.skipped} already done, {run.failed_to_run} failed "
          f"to run) on {run.workers} workers in {run.wall_s:.1f} s: "
          f"{run.runs_per_hour:,.0f} runs/hour including the cluster's start")
    print(_report(campaign, args.out, run.wall_s if run.skipped == 0 else None))
    return 0


def _replay(args: argparse.Namespace) -> int:
    from hil.campaign.replay import replay_sample
    from hil.campaign.spec import CampaignError
    campaign = _campaign(args.file, None)
    out = args.out or Path("out/replay") / f"{campaign.name}-{args.sample}"
    try:
        facts = replay_sample(campaign, args.sample, out)
    except CampaignError as e:
        print(f"{PROG}: {e}", file=sys.stderr)
        return 2
    for name, value in facts["inputs"].items():
        print(f"  {name:<36} {value:.6g}")
    m = facts["metrics"]
    print(f"force: rms {m['force']['rms_error_N']:.3f} N, overshoot {m['force']['step_overshoot_pct']} %,"
          f" settles {m['force']['settle_samples']} | velocity: rms {m['velocity']['rms_error_mps']:.4f}"
          f" m/s, settles {m['velocity']['settle_samples']} | {m['stop_reason']}")
    print("within the bounds" if not facts["violations"] else
          "breaks: " + "; ".join(facts["violations"]))
    print(f"figures, record, bus log and replay.json in {out}/")
    return 0


def _throughput(args: argparse.Namespace) -> int:
    from hil.campaign.throughput import throughput_lines
    print("\n".join(throughput_lines(_campaign(args.file, None), args.samples)))
    return 0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog=PROG, description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog=__doc__.split("\n\n", 1)[1])
    sub = ap.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="run the samples not done yet, then write the report")
    run.add_argument("file", type=Path, help="campaign TOML (hil/campaigns/*.toml)")
    run.add_argument("--out", type=Path, default=Path("out/campaign"), help="results root")
    run.add_argument("--scheduler", help="a dask scheduler address, e.g. tcp://HOST:8786 "
                     "(default: a LocalCluster on this machine)")
    run.add_argument("--workers", type=int, help="LocalCluster worker processes (default: one per core)")
    run.add_argument("--samples", type=int, help="random draws per grid point instead of the file's")
    run.add_argument("--fresh", action="store_true", help="discard earlier results of this campaign")
    rep = sub.add_parser("report", help="figures and summary from the results so far")
    rep.add_argument("file", type=Path)
    rep.add_argument("--out", type=Path, default=Path("out/campaign"))
    rep.add_argument("--samples", type=int)
    rp = sub.add_parser("replay", help="one sample as a single run with figures")
    rp.add_argument("file", type=Path)
    rp.add_argument("--sample", type=int, required=True, help="its sample_id")
    rp.add_argument("--out", type=Path, help="output directory (default out/replay/<name>-<id>)")
    tp = sub.add_parser("throughput", help="runs per hour with 1 and 2 worker processes")
    tp.add_argument("file", type=Path)
    tp.add_argument("--samples", type=int, default=60)
    args = ap.parse_args(argv)
    if getattr(args, "workers", None) is not None and args.workers < 1:
        ap.error("--workers must be >= 1")
    if getattr(args, "samples", None) is not None and args.samples < 1:
        ap.error("--samples must be >= 1")
    if args.command == "run":
        return _run(args)
    if args.command == "report":
        print(_report(_campaign(args.file, args.samples), args.out))
        return 0
    if args.command == "replay":
        return _replay(args)
    return _throughput(args)


if __name__ == "__main__":
    sys.exit(main())
