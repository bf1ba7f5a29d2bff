"""The whole bench in this process, for a console or a test with no CAN hardware and no vcan:
a python-can virtual bus, the drive firmware on it (loaded with cffi, booting from a file-
backed parameter store like hdc-drive does) and the free-running plant node.

    with LoopbackBench(store_path=Path("out/console/store.bin")) as bench:
        bus = bench.connect()          # a python-can Bus for the host side
"""
from __future__ import annotations

import itertools
from pathlib import Path
from typing import Any

import can

import drivecore

from hil.bench.in_process_drive import InProcessDrive
from hil.bench.plant_node import PlantNode
from hil.scenario import DEFAULT_SCENARIO, load_scenario

# The store's geometry on the STM32G474 (two 2 KiB pages, the last of the flash) and on Linux.
STORE_PAGE_SIZE = 2048
STORE_PAGES = 2
# How long the plant waits for the in-process drive's TORQUE_CMD. The drive is served by a
# thread of this process: it cannot be lost on its own, and a late answer is a busy machine
# (measured: 1 to 3 answers a run later than the node's 50 ms under two busy loops), which
# the node's default would count as lost, moving on with the arm held for that cycle while the
# drive ran: a slow bench must be a paused world, not a different one.
REPLY_TIMEOUT_S = 5.0

_channels = itertools.count()


class StoreError(RuntimeError):
    """The parameter store file cannot be used; the message says why."""


class LoopbackBench:
    def __init__(self, *, scenario: Path = DEFAULT_SCENARIO, store_path: Path | None = None,
                 speed: float = 1.0, with_plant: bool = True, host_paced: bool = True) -> None:
        """with_plant=False: only the drive; the caller brings its own plant on connect().
        host_paced (the default): during a run each task cycle waits for the host's set-point
        of its period (PlantNode), so a console thread that a busy desktop delays pauses the
        emulated world instead of handing the drive a late step."""
        self.fw = drivecore.load("f32")
        self.channel = f"hdc-loopback-{next(_channels)}"
        self.scenario = load_scenario(scenario)
        self.store_path = store_path
        self.speed = speed
        self.with_plant = with_plant
        self.host_paced = host_paced
        self._buses: list[can.BusABC] = []
        self._flash_file: Any = None
        self.drive: InProcessDrive | None = None
        self.node: PlantNode | None = None

    def _open_store(self) -> Any:
        if self.store_path is None:
            return None
        ffi, lib = self.fw.ffi, self.fw.lib
        self.store_path.parent.mkdir(parents=True, exist_ok=True)
        self._flash_file = ffi.new("hdc_flash_file *")
        flash = ffi.new("hdc_flash *")
        rc = lib.hdc_flash_file_open(self._flash_file, flash, str(self.store_path).encode(),
                                     STORE_PAGE_SIZE, STORE_PAGES)
        if rc != 0:
            raise StoreError(f"cannot use {self.store_path} as the parameter store (code {rc}): "
                             f"it must be a {STORE_PAGE_SIZE * STORE_PAGES}-byte store file; "
                             "delete it to start from defaults")
        return flash

    def _bus(self) -> can.BusABC:
        bus = can.Bus(interface="virtual", channel=self.channel, receive_own_messages=False)
        self._buses.append(bus)
        return bus

    def start(self) -> LoopbackBench:
        from hil.bench.firmware_config import RunVariant, firmware_config
        # the drive's configuration without a store: the scenario's; with one: what it holds
        cfg = firmware_config(self.fw, self.scenario, RunVariant("console"))
        self.drive = InProcessDrive(self._bus(), cfg, self.fw, store=self._open_store(),
                                    report_tick_time=True).start()
        if self.with_plant:
            self.node = PlantNode(self.scenario, self._bus(), speed=self.speed,
                                  reply_timeout_s=REPLY_TIMEOUT_S,
                                  host_paced=self.host_paced).start()
        return self

    def connect(self) -> can.BusABC:
        """A new bus endpoint for the host side."""
        return self._bus()

    def stop(self) -> None:
        if self.node is not None:
            self.node.stop()
        if self.drive is not None:
            self.drive.stop()
        if self._flash_file is not None:
            self.fw.lib.hdc_flash_file_close(self._flash_file)
            self._flash_file = None
        for bus in self._buses:
            bus.shutdown()
        self._buses.clear()

    def __enter__(self) -> LoopbackBench:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()
