"""The HIL bench on real virtual CAN: `python -m hil.bench.vcan` (what `make hil-vcan` runs).

The firmware runs as its own process (build/native/hdc-drive) on a SocketCAN interface, the
bench talks to it through python-can's socketcan interface with the same run loop as the
loopback bench, and can-utils' `candump -l` records the bus beside them. Writes what
`make demo` writes, to out/vcan/, plus candump_<run>.log.

Where this machine's kernel has no vcan, the same command re-runs itself inside a VM that has
(hil/bench/vm.py); pass --here to refuse that, --vm to force it."""
from __future__ import annotations

import argparse
import dataclasses
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import can

import drivecore

from hil.bench.lockstep import Bench, BenchTiming, RunRecord
from hil.bench.firmware_config import RunVariant, firmware_config, write_config_file
from hil.experiments.paper import VARIANTS, summary, write_outputs
from hil.scenario import DEFAULT_SCENARIO, Scenario, load_scenario, load_scenario_for

REPO = Path(__file__).resolve().parents[2]
DRIVE_BINARY = REPO / "build" / "native" / "hdc-drive"


def socketcan_available(channel: str) -> bool:
    """True if this kernel has SocketCAN and `channel` exists."""
    try:
        with socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW) as s:
            s.bind((channel,))
        return True
    except (OSError, AttributeError):
        return False


def realtime_prefix(cpu: int | None, priority: int) -> list[str]:
    """chrt/taskset (util-linux) before a command that has no real-time set-up of its own
    (hdc-drive): SCHED_FIFO and one CPU where they are installed and allowed; else nothing."""
    if shutil.which("chrt") is None or shutil.which("taskset") is None:
        return []
    if subprocess.call(["chrt", "-f", str(priority), "true"], stderr=subprocess.DEVNULL) != 0:
        return []   # not permitted here: the figures then say SCHED_OTHER
    prefix = ["chrt", "-f", str(priority)]
    return prefix + (["taskset", "-c", str(cpu)] if cpu is not None else [])


class DriveProcess:
    """build/native/hdc-drive as a child process.

    In follow mode the drive's SYNC watchdog is off unless `sync_watchdog_ms` is given: the
    lockstep bench is a master in simulated time, and a bench slowed by a busy machine (or
    QEMU's TCG) is a paused world, not a dead one. Only a test of the dead-bench detection
    sets it."""

    def __init__(self, channel: str, config: Path, *, mode: str = "follow",
                 extra: list[str] | None = None, stats: Path | None = None,
                 sync_watchdog_ms: int = 0, prefix: list[str] | None = None) -> None:
        if not DRIVE_BINARY.exists():
            raise FileNotFoundError(f"{DRIVE_BINARY} is missing: run `make native`")
        self.argv = [*(prefix or []), str(DRIVE_BINARY), "--interface", channel, "--config",
                     str(config), "--mode", mode, *(extra or [])]
        if mode == "follow":
            self.argv += ["--sync-watchdog-ms", str(sync_watchdog_ms)]
        if stats is not None:
            self.argv += ["--stats", str(stats)]
        self.proc: subprocess.Popen[bytes] | None = None

    def __enter__(self) -> DriveProcess:
        self.proc = subprocess.Popen(self.argv)
        time.sleep(0.2)   # let it bind before the first frame
        if self.proc.poll() is not None:
            raise RuntimeError(f"hdc-drive exited at start with code {self.proc.returncode}")
        return self

    def kill(self) -> None:
        assert self.proc is not None
        self.proc.kill()
        self.proc.wait()

    def stop(self) -> int:
        assert self.proc is not None
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                self.proc.kill()
        return self.proc.wait()

    def __exit__(self, *exc: object) -> None:
        self.stop()


class Candump:
    """can-utils' candump -l on `channel`, writing into `directory`; flushed on SIGINT."""

    def __init__(self, channel: str, directory: Path) -> None:
        self.channel = channel
        self.directory = directory
        self.proc: subprocess.Popen[bytes] | None = None
        self.path: Path | None = None

    def __enter__(self) -> Candump:
        before = set(self.directory.glob("candump-*.log"))
        # a large socket buffer (root: SO_RCVBUFFORCE) so a starved candump drops nothing
        self.proc = subprocess.Popen(["candump", "-l", "-r", "8388608", self.channel],
                                     cwd=self.directory,
                                     stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        self._before = before
        time.sleep(0.2)
        if self.proc.poll() is not None:
            raise RuntimeError("candump exited: " + self.proc.stderr.read().decode()  # type: ignore[union-attr]
                               + " (apt-get install can-utils)")
        return self

    def __exit__(self, *exc: object) -> None:
        assert self.proc is not None
        self.proc.send_signal(signal.SIGINT)
        self.proc.wait(timeout=5)
        new = sorted(set(self.directory.glob("candump-*.log")) - self._before)
        self.path = new[-1] if new else None


def run_vcan(scenario: Scenario, variant: RunVariant, channel: str, out: Path,
             timing: BenchTiming | None = None) -> tuple[RunRecord, Path | None]:
    """One lockstep run with the firmware process on `channel`, recorded by candump."""
    out.mkdir(parents=True, exist_ok=True)
    fw = drivecore.load("f32")
    cfg_path = write_config_file(fw, firmware_config(fw, scenario, variant),
                                 out / f"drive_{variant.name}.cfg")
    with Candump(channel, out) as dump:
        with can.Bus(interface="socketcan", channel=channel) as bus, \
                DriveProcess(channel, cfg_path):
            rec = Bench(scenario, bus, timing=timing).run()
        time.sleep(0.1)
    log = None
    if dump.path is not None:
        log = dump.path.rename(out / f"candump_{variant.name}.log")
    return rec, log


def run_realtime(scenario_path: Path, channel: str, out: Path, joint_ratio: int | None = None,
                 deadline_us: int = 900) -> dict:
    """The paper task in real time: hdc-drive --mode master keeps the time, the follower
    (hil.bench.follower, its own process, SCHED_FIFO where allowed) answers on SocketCAN;
    the figures of both, written to out/figures.json. Figures only: under QEMU's TCG a 1 kHz
    cycle is not dependable, and nothing here fails because of that."""
    from hil.bench.realtime import run_pair
    scenario = load_scenario(scenario_path)
    if joint_ratio is not None:
        scenario = dataclasses.replace(scenario, controller=dataclasses.replace(
            scenario.controller, joint_ratio=joint_ratio))
    out.mkdir(parents=True, exist_ok=True)
    fw = drivecore.load("f32")
    cfg_path = write_config_file(fw, firmware_config(fw, scenario, VARIANTS[0]),
                                 out / "drive.cfg")
    cpus = sorted(os.sched_getaffinity(0))
    cpu_drive, cpu_follower = (cpus[0], cpus[-1]) if len(cpus) >= 2 else (None, None)
    follower = [sys.executable, "-m", "hil.bench.follower", "--interface", "socketcan",
                "--channel", channel, "--scenario", str(scenario_path),
                "--deadline-us", str(deadline_us), "--report", str(out / "follower.json"),
                "--priority", "70", "--silence-s", "5", "--timeout-s", "60"]
    if cpu_follower is not None:
        follower += ["--cpu", str(cpu_follower)]
    if joint_ratio is not None:
        follower += ["--joint-ratio", str(joint_ratio)]
    prefix = realtime_prefix(cpu_drive, 80)
    # a VM's timer jitter (10-20 ms at p99) would fault a drive holding 3 cycles: bridge the
    # most the parameter table allows (10)
    drive = DriveProcess(channel, cfg_path, mode="master", stats=out / "drive.json",
                         extra=["--deadline-us", str(deadline_us), "--meas-hold-max", "10"],
                         prefix=prefix)
    figures = {"transport": f"SocketCAN {channel}",
               "drive_process": "hdc-drive --mode master",
               "drive_scheduling": " ".join(prefix) if prefix else "SCHED_OTHER (no chrt)",
               "deadline_us": deadline_us, "meas_hold_max": 10,
               "joint_period_us": scenario.controller.joint_period * 1e6,
               **run_pair(follower, drive.argv, out, timeout_s=180.0)}
    (out / "figures.json").write_text(json.dumps(figures, indent=2) + "\n")
    return figures


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m hil.bench.vcan", description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", type=Path, default=DEFAULT_SCENARIO)
    ap.add_argument("--out", type=Path, default=Path("out/vcan"))
    ap.add_argument("--channel", default="vcan0")
    where = ap.add_mutually_exclusive_group()
    where.add_argument("--here", action="store_true", help="never boot a VM")
    where.add_argument("--vm", action="store_true", help="always run inside the VM")
    ap.add_argument("--pytest", action="store_true",
                    help="after the runs, also run the vcan test suite (tests/vcan) there")
    args = ap.parse_args(argv)

    if args.vm or (not args.here and not socketcan_available(args.channel)):
        from hil.bench.vm import run_in_vm
        inner = [sys.executable, "-m", "hil.bench.vcan", "--here", "--scenario", str(args.scenario),
                 "--out", str(args.out), "--channel", args.channel]
        if args.pytest:
            inner.append("--pytest")
        forward = " ".join(f"{k}={os.environ[k]}" for k in ("HDC_HOST_METRICS",) if k in os.environ)
        print(f"{args.channel} is not available here: running inside a VM")
        return run_in_vm(f"{forward} {' '.join(inner)}".strip(), channel=args.channel)
    if not socketcan_available(args.channel):
        print(f"hil.bench.vcan: no SocketCAN interface {args.channel!r}. On a Linux machine with vcan: "
              f"sudo modprobe vcan && sudo ip link add dev {args.channel} type vcan && "
              f"sudo ip link set up {args.channel}", file=sys.stderr)
        return 2

    scenario = load_scenario_for("python -m hil.bench.vcan", args.scenario)
    print(f"Running {scenario.title} over SocketCAN {args.channel}: firmware process "
          f"{DRIVE_BINARY.name}, bench on python-can socketcan, candump -l recording")
    records = {}
    for variant in VARIANTS:
        rec, log = run_vcan(scenario, variant, args.channel, args.out)
        records[variant.name] = rec
        print(f"  {variant.name}: {len(rec.frames)} frames, candump log {log}")
    metrics = write_outputs(args.out, records)
    from hil.bench.realtime import describe
    for ratio, deadline, sub in ((None, 900, "realtime_1kHz"), (1, 9000, "realtime_100Hz")):
        rt = run_realtime(args.scenario, args.channel, args.out / sub, ratio, deadline)
        print(describe(f"real time, {sub}: hdc-drive is the cycle master, the follower answers "
                       "(figures only)", rt), flush=True)
    (args.out / "environment.json").write_text(json.dumps(
        {"uname": " ".join(os.uname()), "python": sys.version.split()[0]}, indent=2) + "\n")
    print(summary(metrics, records))
    print(f"Outputs in {args.out}/")
    if args.pytest:
        env = {**os.environ, "HDC_VCAN": args.channel}
        rc = subprocess.call([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                              "tests/vcan"], env=env)
        # the drive-agnostic suite, against hdc-drive on this vcan (tests/conftest.py --target)
        rc_target = subprocess.call([sys.executable, "-m", "pytest", "-q", "-p",
                                     "no:cacheprovider", "tests/target", "--target", "vcan",
                                     "--channel", args.channel], env=env)
        return rc or rc_target
    return 0


if __name__ == "__main__":
    sys.exit(main())
