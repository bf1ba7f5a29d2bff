"""Helpers of the process-level boot tests: hdc-boot and its images as real processes on the
boot bench (hil/bench/boot_bench.py: a frame pipe bridged to a python-can virtual bus), the
factory flash file, and a udsoncan client that gives up at once when the drive's process is
gone (a power cut) instead of waiting out its timeouts."""
from __future__ import annotations

import contextlib
import re
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest
from udsoncan.client import Client
from udsoncan.connections import BaseConnection
from udsoncan.exceptions import TimeoutException

from hil.bench.boot_bench import BOOT_BINARY, TEST_IMAGES, BootBench
from host.flash import dids, factory, image, keys, uds_link
from host.flash.flasher import FlashError, Flasher

DRIVE_ARGS = ["--sync-watchdog-ms", "0"]     # lockstep: the plant node is the cycle master
SERVICE_KEY = keys.DEV_KEYS / "service.pem"
HANG_GUARD_S = 60.0                          # never a measurement: only against a hang


def image_path(name: str) -> Path:
    """build/native/test-images/NAME.hdcimg (make native-images), or skip saying so."""
    path = TEST_IMAGES / f"{name}.hdcimg"
    if not path.exists() or not BOOT_BINARY.exists():
        pytest.skip(f"{path.name} or hdc-boot is missing: run `make native native-images`")
    return path


def images(name: str) -> dict[int, bytes]:
    return image.read_images(image_path(name))


def write_factory(flash: Path, name: str, *, slot: int = 0) -> None:
    img = factory.image_for_slot(image_path(name), slot)
    factory.write_flash_file(flash, bytes(factory.factory_flash(img, slot=slot)))


def write_after_rollback(flash: Path, old: str, failed: str) -> None:
    """Slot A: `old`, confirmed (sequence 1); slot B: `failed`, installed (sequence 2) and tried
    but never confirmed: a drive that rolled back from a failed trial. The next download goes
    to B and erases a real image there, so a cut during the erase leaves real debris."""
    data = factory.factory_flash(factory.image_for_slot(image_path(old), 0), slot=0)
    img = factory.image_for_slot(image_path(failed), 1)
    base = factory.slot_offset(1)
    data[base:base + len(img)] = img
    data[base + image.MARK_INSTALLED:base + image.MARK_INSTALLED + 8] = image.installed_mark(2)
    data[base + image.MARK_TRIED:base + image.MARK_TRIED + 8] = image.TRIED_VALUE
    factory.write_flash_file(flash, bytes(data))


class PowerAwareConnection(BaseConnection):
    """python can-isotp under udsoncan, but a wait ends as soon as `alive()` says the drive's
    process is gone: a request in flight at a power cut fails at once (as a timeout)."""

    def __init__(self, inner: BaseConnection, alive: Callable[[], bool]) -> None:
        super().__init__("power-aware")
        self.inner = inner
        self.alive = alive

    def open(self) -> PowerAwareConnection:
        self.inner.open()
        return self

    def close(self) -> None:
        self.inner.close()

    def is_open(self) -> bool:
        return self.inner.is_open()

    def __enter__(self) -> PowerAwareConnection:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def specific_send(self, payload: bytes, timeout: float | None = None) -> None:
        if not self.alive():
            raise TimeoutException("the drive's process is gone (power cut)")
        self.inner.specific_send(payload, timeout)

    def specific_wait_frame(self, timeout: float | None = None) -> bytes | None:
        deadline = time.monotonic() + (timeout if timeout is not None else HANG_GUARD_S)
        while True:
            try:
                return self.inner.specific_wait_frame(timeout=0.05)
            except TimeoutException:
                if not self.alive():
                    raise TimeoutException("the drive's process is gone (power cut)") from None
                if time.monotonic() > deadline:
                    raise

    def empty_rxqueue(self) -> None:
        self.inner.empty_rxqueue()

    def empty_txqueue(self) -> None:
        self.inner.empty_txqueue()


class PowerCut(Exception):
    """Raised by the test hooks once the drive's process is gone."""


@contextlib.contextmanager
def client_for(bench: BootBench, *, power_aware: bool = True) -> Iterator[Client]:
    conn: BaseConnection = uds_link.connection(bench.connect())
    if power_aware:
        conn = PowerAwareConnection(conn, lambda: bench.alive)
    with uds_link.open_connection_client(conn, service_key=keys.load_private(SERVICE_KEY)) as client:
        yield client


def flasher_for(client: Client, bench: BootBench, **hooks: Any) -> Flasher:
    """A Flasher whose waits stop at a power cut (PowerCut) instead of running to their guard."""
    user = hooks.pop("on_request", None)

    def on_request(step: str) -> None:
        if user is not None:
            user(step)
        if not bench.alive:
            raise PowerCut(f"the drive's process is gone before {step}")
    return Flasher(client, on_request=on_request, attach_timeout_s=HANG_GUARD_S, **hooks)


def read_running(client: Client) -> tuple[str, dids.BootState]:
    """F189 and FD00 of what answers now, retried while it boots (hang guard only)."""
    deadline = time.monotonic() + HANG_GUARD_S
    while True:
        try:
            r = client.read_data_by_identifier([dids.SOFTWARE_VERSION, dids.BOOT_STATE])
            return r.service_data.values[dids.SOFTWARE_VERSION], r.service_data.values[dids.BOOT_STATE]
        except TimeoutException:
            if time.monotonic() > deadline:
                raise
            time.sleep(0.1)


def await_application(client: Client, slot: str | None = None) -> tuple[str, dids.BootState]:
    """F189/FD00 once an image (not the bootloader's listen window) answers, from `slot` if given."""
    deadline = time.monotonic() + HANG_GUARD_S
    while True:
        version, state = read_running(client)
        if state.running is not None and (slot is None or state.running == slot):
            return version, state
        if time.monotonic() > deadline:
            raise AssertionError(f"no image answered from slot {slot}: last FD00 {state}")
        time.sleep(0.1)


def flash_ops(log_text: str) -> list[str]:
    """The flash ops one power-on traced (--flash-trace), in order, across its execs."""
    return re.findall(r"^flash op \d+: (.*)$", log_text, re.M)


__all__ = ["BootBench", "DRIVE_ARGS", "FlashError", "PowerCut", "await_application",
           "client_for", "flash_ops", "flasher_for", "image_path", "images", "read_running",
           "write_after_rollback", "write_factory"]
