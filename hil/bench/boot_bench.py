"""The loopback bench for flashing: hdc-boot as a process on a frame pipe, bridged into a
python-can virtual bus, with the plant node (the cycle master) on the same bus.

No SocketCAN is needed (this machine, CI): build/native/hdc-boot gets one end of a
`socketpair(AF_UNIX, SOCK_SEQPACKET)` as `--interface fd:N` (firmware/ports/linux/frame_pipe.h);
the bridge forwards every frame between the other end and the virtual bus named `channel`,
where any number of python-can users meet (the flasher, hdcon, the plant node, a test).
Nothing that is flashed runs inside this Python process (design Q3): hdc-boot verifies a slot of
the flash file and fexecve()s it in its own process, the image answers on the same pipe, and an
ECU reset is an exec back into hdc-boot (same PID).

    bench = BootBench(flash_file, log=tmp / "boot.log", image_args=["--sync-watchdog-ms", "0"])
    bench.power_on()                      # hdc-boot starts, decides, boots an image
    bus = bench.connect()                 # a python-can bus on the same virtual channel
    bench.power_cut()                     # SIGKILL of the PID: a power cut
    bench.decide()                        # what the next power-on would boot (JSON)
    bench.close()

Power-cut injection for tests: `power_on(cut_after_ops=n, tear=True)` makes hdc-boot (and the
image it starts, and the next exec) kill itself at flash op n+1 (firmware/ports/linux/boot_cut.h).
"""
from __future__ import annotations

import itertools
import json
import os
import signal
import subprocess
import threading
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any, TextIO

import can

from hil.bench.frame_pipe import FramePipeBus, socketpair
from hil.bench.plant_node import PlantNode
from hil.scenario import DEFAULT_SCENARIO, load_scenario
from protocol.dbc import load_database

REPO = Path(__file__).resolve().parents[2]
BOOT_BINARY = REPO / "build" / "native" / "hdc-boot"
TEST_IMAGES = REPO / "build" / "native" / "test-images"
_channels = itertools.count()
# what only the drive sends: its torque answer and status (the plant sends SYNC and the rest)
DRIVE_FRAME_IDS = frozenset(load_database().get_message_by_name(name).frame_id
                            for name in ("TORQUE_CMD", "DRIVE_STATUS"))


class BootBenchError(RuntimeError):
    """The bench cannot start or lost its process; the message says what to check."""


class FramePipeBridge:
    """Two threads: frames from the pipe onto the virtual bus and back. A detached (or dead)
    pipe is a drive without power: frames for it are dropped, as on a bus."""

    def __init__(self, channel: str) -> None:
        self.channel = channel
        self._bus = can.Bus(interface="virtual", channel=channel, receive_own_messages=False)
        self._pipe: FramePipeBus | None = None
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self.to_pipe = 0
        self.from_pipe = 0
        self._threads = [threading.Thread(target=self._pump_out, name="pipe->bus", daemon=True),
                         threading.Thread(target=self._pump_in, name="bus->pipe", daemon=True)]
        for t in self._threads:
            t.start()

    def attach(self, pipe: FramePipeBus) -> None:
        with self._lock:
            old, self._pipe = self._pipe, pipe
        if old is not None:
            old.shutdown()

    def detach(self) -> None:
        with self._lock:
            old, self._pipe = self._pipe, None
        if old is not None:
            old.shutdown()

    def _pump_out(self) -> None:
        while not self._stop.is_set():
            pipe = self._pipe
            if pipe is None or pipe.closed:
                time.sleep(0.005)
                continue
            try:
                msg = pipe.recv(timeout=0.05)
            except (can.CanError, OSError, ValueError):
                continue   # the pipe was shut down under us (power-on of a new process)
            if msg is not None:
                self.from_pipe += 1
                self._bus.send(msg)

    def _pump_in(self) -> None:
        while not self._stop.is_set():
            msg = self._bus.recv(timeout=0.05)
            pipe = self._pipe
            if msg is None or pipe is None or pipe.closed:
                continue
            try:
                pipe.send(msg)
                self.to_pipe += 1
            except (can.CanError, OSError, ValueError):
                pass       # powered off in between: the frame is lost, as on a bus

    def close(self) -> None:
        self._stop.set()
        for t in self._threads:
            t.join(timeout=2.0)
        self.detach()
        self._bus.shutdown()


class BootBench:
    """hdc-boot on a flash file, on a frame pipe bridged to the virtual bus `channel`."""

    def __init__(self, flash: Path, *, log: Path, image_args: Sequence[str] = (),
                 channel: str | None = None, listen_ms: int = 100,
                 boot_binary: Path = BOOT_BINARY) -> None:
        if not boot_binary.exists():
            raise BootBenchError(f"{boot_binary} is missing: run `make native`")
        self.flash = Path(flash)
        self.log_path = Path(log)
        self.image_args = list(image_args)
        self.listen_ms = listen_ms
        self.boot_binary = boot_binary
        self.channel = channel or f"boot-bench-{os.getpid()}-{next(_channels)}"
        self.bridge = FramePipeBridge(self.channel)
        self.proc: subprocess.Popen[bytes] | None = None
        self.power_ons = 0
        self._log: TextIO | None = None
        self._buses: list[can.BusABC] = []
        self.plant: PlantNode | None = None

    # ------------------------------------------------------------------ power
    def argv(self, *, fd: int, programming: bool = False, cut_after_ops: int | None = None,
             tear: bool = False, flash_trace: bool = False) -> list[str]:
        argv = [str(self.boot_binary), "--interface", f"fd:{fd}", "--flash", str(self.flash),
                "--listen-ms", str(self.listen_ms)]
        if programming:
            argv.append("--programming")
        if cut_after_ops is not None:
            argv += ["--cut-after-ops", str(cut_after_ops)] + (["--cut-tear"] if tear else [])
        if flash_trace:
            argv.append("--flash-trace")
        return argv + ["--", *self.image_args]

    def power_on(self, *, programming: bool = False, cut_after_ops: int | None = None,
                 tear: bool = False, flash_trace: bool = False) -> int:
        """Start hdc-boot (the drive's power comes on); returns its PID."""
        if self.alive:
            raise BootBenchError("the drive is already powered: power_cut() first")
        ours, theirs = socketpair()
        self.power_ons += 1
        log = self._open_log()
        log.write(f"--- power-on {self.power_ons}\n")
        log.flush()
        try:
            self.proc = subprocess.Popen(
                self.argv(fd=theirs.fileno(), programming=programming, cut_after_ops=cut_after_ops,
                          tear=tear, flash_trace=flash_trace),
                pass_fds=[theirs.fileno()], stdin=subprocess.DEVNULL, stdout=log, stderr=log,
                cwd=REPO)
        finally:
            theirs.close()
        self.bridge.attach(FramePipeBus(sock=ours))
        return self.proc.pid

    @property
    def alive(self) -> bool:
        return self.proc is not None and self.proc.poll() is None

    @property
    def pid(self) -> int | None:
        return self.proc.pid if self.proc is not None else None

    def power_cut(self) -> int | None:
        """SIGKILL of the drive's PID (hdc-boot or the image it became); its exit status."""
        if self.proc is None:
            return None
        if self.proc.poll() is None:
            os.kill(self.proc.pid, signal.SIGKILL)
        rc = self.proc.wait(timeout=10)
        self.bridge.detach()
        return rc

    def wait_exit(self, timeout_s: float) -> int:
        """The process's exit status once it ends by itself (a power cut injected by
        --cut-after-ops, or an image that exits); BootBenchError if it is still running."""
        assert self.proc is not None
        try:
            rc = self.proc.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            raise BootBenchError(f"the drive (PID {self.proc.pid}) still runs after {timeout_s} s") from None
        self.bridge.detach()
        return rc

    # ------------------------------------------------------------------ the bus
    def connect(self) -> can.BusABC:
        """A python-can bus on the bench's virtual channel (closed by close())."""
        bus = can.Bus(interface="virtual", channel=self.channel, receive_own_messages=False)
        self._buses.append(bus)
        return bus

    def start_plant(self, *, speed: float = 50.0, reply_timeout_s: float = 0.05,
                    scenario: Path = DEFAULT_SCENARIO, host_paced: bool = False) -> PlantNode:
        """The emulated arm and cycle master on the bus: SYNC, joint and force frames
        (host_paced: a run's task cycles wait for the host's set-points, PlantNode)."""
        if self.plant is None:
            self.plant = PlantNode(load_scenario(scenario), self.connect(), speed=speed,
                                   reply_timeout_s=reply_timeout_s,
                                   host_paced=host_paced).start()
        return self.plant

    def stop_plant(self) -> None:
        if self.plant is not None:
            self.plant.stop()
            self.plant = None

    def await_answer(self, timeout_s: float = 10.0) -> bool:
        """Until the drive sends a frame, or its process ends (BootBenchError with the log).
        False if neither happened within timeout_s (a loaded machine: the caller's own
        timeouts say more)."""
        bus = can.Bus(interface="virtual", channel=self.channel, receive_own_messages=False)
        try:
            deadline = time.monotonic() + timeout_s
            while time.monotonic() < deadline:
                if not self.alive:
                    tail = "\n".join(self.log_text().splitlines()[-5:])
                    raise BootBenchError(f"the drive's process ended at start ({self.log_path}):"
                                         f"\n{tail}")
                msg = bus.recv(timeout=0.1)
                if msg is not None and msg.arbitration_id in DRIVE_FRAME_IDS:
                    return True
            return False
        finally:
            bus.shutdown()

    # ------------------------------------------------------------------ inspection
    def decide(self) -> dict[str, Any]:
        """What a power-on would decide now (hdc-boot --decide-only; writes nothing)."""
        out = subprocess.run([str(self.boot_binary), "--flash", str(self.flash), "--decide-only"],
                             check=True, capture_output=True, text=True, timeout=60)
        return json.loads(out.stdout)

    def log_text(self) -> str:
        if self._log is not None:
            self._log.flush()
        return self.log_path.read_text() if self.log_path.exists() else ""

    def _open_log(self) -> TextIO:
        if self._log is None:
            self.log_path.parent.mkdir(parents=True, exist_ok=True)
            self._log = self.log_path.open("a")
        return self._log

    # ------------------------------------------------------------------ life
    def close(self) -> None:
        self.stop_plant()
        if self.alive:
            self.power_cut()
        self.bridge.close()
        for bus in self._buses:
            bus.shutdown()
        self._buses.clear()
        if self._log is not None:
            self._log.close()
            self._log = None

    stop = close   # as hil.bench.loopback.LoopbackBench, for the console's Connection

    def __enter__(self) -> BootBench:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def powered_drive(flash: Path, *, log: Path, scenario: Path = DEFAULT_SCENARIO,
                  store: Path | None = None, speed: float = 50.0,
                  reply_timeout_s: float = 0.05) -> BootBench:
    """A drive with its bootloader on this machine, powered on: hdc-boot on `flash` and the
    plant node of `scenario` as the cycle master (`hdcon --boot-flash`, `python -m host.flash
    --bench`). The image it boots gets the scenario's configuration (written beside the log,
    in this build's format: an image built from other sources refuses it and says so in the
    log), the parameter store `store` if given, and no SYNC watchdog: the Python plant is not
    real time, and a stall of it is a paused bench, not a lost master. Close it when done.
    BootBenchError if the drive's process ends before it answers (its log says why)."""
    import drivecore

    from hil.bench.firmware_config import RunVariant, firmware_config, write_config_file
    fw = drivecore.load("f32")
    sc = load_scenario(scenario)
    log = Path(log)
    log.parent.mkdir(parents=True, exist_ok=True)
    args = ["--sync-watchdog-ms", "0"]
    if store is not None:     # it boots with what the store holds (the defaults if nothing)
        args += ["--store", str(store)]
    else:
        config = write_config_file(fw, firmware_config(fw, sc, RunVariant("console")),
                                   log.with_suffix(".config"))
        args += ["--config", str(config)]
    bench = BootBench(flash, log=log, image_args=args)
    try:
        bench.power_on()
        bench.start_plant(speed=speed, reply_timeout_s=reply_timeout_s, scenario=scenario,
                          host_paced=True)   # the host is a console: see LoopbackBench
        bench.await_answer()
    except BaseException:
        bench.close()
        raise
    return bench
