"""The firmware in-process: the drive application (firmware/drive) loaded through cffi.

Two ways to put it on a bus: `handle(frame) -> frames` is the drive as a node of
hil.bench.sync_bus (the lockstep loopback: called in the bench's own thread, no hand-off),
and `start()` serves a python-can Bus of its own from a thread (the console's loopback bench,
where a free-running plant and a host share a virtual bus). Either way the bench's run loop
talks only to its own Bus and cannot tell this from the firmware running as a separate
process on SocketCAN."""
from __future__ import annotations

import threading
import time
from typing import Any

import can

import drivecore
from protocol.codec import load_database

# the joint tick runs on SYNC; its time is reported as the Linux port does (DRIVE_STATUS)
SYNC_ID = load_database().get_message_by_name("SYNC").frame_id


class FirmwareError(RuntimeError):
    """The firmware refused its configuration; the message carries its reason."""


class InProcessDrive:
    """The drive firmware on a python-can bus, one frame in -> hdc_drive_receive -> frames out."""

    def __init__(self, bus: can.BusABC | None, cfg: Any, fw: drivecore.Firmware | None = None,
                 limits: Any = None, store: Any = None, report_tick_time: bool = False) -> None:
        """`bus`: the bus `start()` serves (None for a drive only called through `handle`).
        `store`: an hdc_flash * to boot from (its parameter set replaces cfg) and to SAVE
        into; None boots with cfg and refuses SAVE, like a drive without a store.
        `report_tick_time`: put the wall time of each joint tick in DRIVE_STATUS, as a port
        does (off by default: the bench's runs stay bit-identical from run to run)."""
        self.fw = fw or drivecore.load("f32")
        ffi, lib = self.fw.ffi, self.fw.lib
        self.bus = bus
        self.drive = ffi.new("hdc_drive *")
        if limits is None:
            limits = ffi.new("hdc_drive_limits *")
            lib.hdc_drive_default_limits(cfg, limits)
        st = lib.hdc_drive_init(self.drive, cfg, limits)
        if st != lib.HDC_OK:
            raise FirmwareError("hdc_drive_init refused the configuration: "
                                + ffi.string(lib.hdc_status_name(st)).decode())
        self.store = store  # kept alive as long as the drive uses it
        self.report_tick_time = report_tick_time
        lib.hdc_drive_boot(self.drive, ffi.NULL if store is None else store)
        self._rx = ffi.new("hdc_can_frame *")
        self._tx = ffi.new("hdc_can_frame *")
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._serve, name="firmware", daemon=True)
        self.lock = threading.Lock()  # held while the firmware handles a frame

    def start(self) -> InProcessDrive:
        if self.bus is None:
            raise ValueError("this drive has no bus to serve: give one, or call handle() "
                             "through hil.bench.sync_bus.SynchronousBus")
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout=2.0)

    def __enter__(self) -> InProcessDrive:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()

    def handle(self, msg: can.Message) -> list[can.Message]:
        """Give one received frame to the firmware; return the frames it wants sent."""
        rx, lib, ffi = self._rx, self.fw.lib, self.fw.ffi
        if msg.is_error_frame or msg.is_remote_frame or msg.is_extended_id or msg.dlc > 8:
            return []
        rx.id = msg.arbitration_id
        rx.dlc = msg.dlc
        # the payload, zero-padded to the struct's 8 bytes, in one copy
        data = msg.data
        ffi.memmove(rx.data, data if len(data) == 8 else bytes(data[:8]).ljust(8, b"\0"), 8)
        out = []
        tx = self._tx
        timed = self.report_tick_time and msg.arbitration_id == SYNC_ID  # the joint tick
        with self.lock:
            t0 = time.perf_counter_ns() if timed else 0
            lib.hdc_drive_receive(self.drive, rx)
            if timed:   # with the cffi call: an upper bound of the C tick
                lib.hdc_drive_report_tick_time(self.drive, min(time.perf_counter_ns() - t0,
                                                               0xFFFFFFFF))
            while lib.hdc_drive_pop_tx(self.drive, tx):
                dlc = tx.dlc
                out.append(can.Message(arbitration_id=tx.id, is_extended_id=False, dlc=dlc,
                                       data=ffi.buffer(tx.data, dlc)[:], check=False))
        return out

    def _serve(self) -> None:
        assert self.bus is not None
        while not self._stop.is_set():
            msg = self.bus.recv(timeout=0.05)
            if msg is None:
                continue
            for reply in self.handle(msg):
                self.bus.send(reply)
