"""Opening the console's CAN bus: any python-can interface, or the built-in loopback bench
(the drive firmware and the emulated arm in this process: a laptop with no CAN at all).

Every failure becomes a ConnectionProblem whose message says what to check."""
from __future__ import annotations

import errno
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import can

LOOPBACK = "loopback"


class ConnectionProblem(RuntimeError):
    pass


@dataclass
class Connection:
    bus: can.BusABC
    description: str
    bench: Any = None   # hil.bench.loopback.LoopbackBench for the loopback interface
    store_lock: "StoreLock | None" = None

    def close(self) -> None:
        try:
            self.bus.shutdown()
        finally:
            if self.bench is not None:
                self.bench.stop()
            if self.store_lock is not None:
                self.store_lock.release()


class StoreLock:
    """The loopback drive's store file, held by one console at a time.

    Each loopback console runs a drive of its own on the file; two on one file would write
    their saves over each other while each showed its own values. The lock is an flock on
    STORE.lock beside it, holding the owner's pid and start time for the refusal; the kernel
    releases it when the process ends, however it ends."""

    def __init__(self, store: Path) -> None:
        import fcntl
        import time
        self.path = store.with_name(store.name + ".lock")
        store.parent.mkdir(parents=True, exist_ok=True)
        self._fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(self._fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            owner = os.pread(self._fd, 200, 0).decode(errors="replace").strip() or "?"
            os.close(self._fd)
            raise ConnectionProblem(
                f"the parameter store {store} is in use by another hdcon ({owner}): two "
                "loopback consoles on one store would save over each other. Quit that one "
                "(`quit`), or give this one its own store: --store OTHER.bin") from None
        os.ftruncate(self._fd, 0)
        stamp = time.strftime("%Y-%m-%d %H:%M:%S")
        os.pwrite(self._fd, f"pid {os.getpid()}, since {stamp}\n".encode(), 0)

    def release(self) -> None:
        if self._fd >= 0:
            os.close(self._fd)        # closing the descriptor drops the flock
            self._fd = -1


def interfaces() -> list[str]:
    return sorted(set(can.interfaces.VALID_INTERFACES) | {LOOPBACK})


def python_can_config() -> tuple[dict[str, Any], str] | None:
    """python-can's own configuration, as can.Bus() without arguments takes it (the variables
    CAN_INTERFACE, CAN_CHANNEL, CAN_BITRATE, CAN_CONFIG, then the [default] section of
    ~/can.conf, /etc/can.conf, ~/.can or ~/.canrc), and where its interface came from; None
    when it names no interface. ConnectionProblem when it names one python-can does not have."""
    from can import util
    env = util.load_environment_config()
    if env.get("interface") or env.get("bustype"):
        source = "CAN_INTERFACE" if os.environ.get("CAN_INTERFACE") else "CAN_CONFIG"
    else:
        files = [os.path.expanduser(f) for f in util.CONFIG_FILES]
        named = [f for f in files if os.path.isfile(f) and (
            util.load_file_config(f).get("interface") or util.load_file_config(f).get("bustype"))]
        if not named:
            return None
        source = named[-1].replace(os.path.expanduser("~"), "~", 1)  # the last read wins
    try:
        config = dict(util.load_config())
    except (can.CanInterfaceNotImplementedError, ValueError) as e:
        raise ConnectionProblem(f"python-can's configuration ({source}) names no interface "
                                f"python-can has ({e}): use one of {', '.join(interfaces())}, "
                                "or --interface") from None
    return config, source


def _open_boot_loopback(flash: Path, *, scenario: Path | None, store: Path | None,
                        speed: float) -> Connection:
    """hdc-boot as a process on the flash file, bridged to a virtual bus with the plant node:
    the drive as on a board, updatable with `flash`. A missing flash file gets the factory
    image (build/native/drive.hdcimg) in slot A, as openocd gives a new board."""
    from hil.bench.boot_bench import BootBenchError, powered_drive
    from hil.bench.loopback import REPLY_TIMEOUT_S
    from hil.scenario import DEFAULT_SCENARIO
    from host.flash import factory
    from host.flash.image import ImageError
    if not flash.exists():
        source = factory.NATIVE_IMAGE
        if not source.exists():
            raise ConnectionProblem(f"{flash} does not exist and {source}, the factory image "
                                    "to start it from, is not built: run `make native-images`")
        try:
            factory.write_flash_file(flash, bytes(factory.factory_flash(
                factory.image_for_slot(source, 0), slot=0)))
        except (ImageError, OSError) as e:
            raise ConnectionProblem(f"cannot write the factory flash {flash}: {e}") from e
    lock = StoreLock(store) if store is not None else None
    try:
        bench = powered_drive(flash, log=flash.with_name(flash.name + ".log"),
                              scenario=scenario or DEFAULT_SCENARIO, store=store, speed=speed,
                              reply_timeout_s=REPLY_TIMEOUT_S)
    except BootBenchError as e:
        if lock is not None:
            lock.release()
        raise ConnectionProblem(str(e)) from e
    except BaseException:
        if lock is not None:
            lock.release()
        raise
    where = f"store {store}" if store else "no parameter store"
    return Connection(bench.connect(), f"loopback bench with bootloader (hdc-boot on {flash}, "
                      f"{where}; its log {bench.log_path})", bench, store_lock=lock)


def open_connection(interface: str, channel: str | None, *, bitrate: int = 1_000_000,
                    scenario: Path | None = None, store: Path | None = None,
                    speed: float = 1.0, boot_flash: Path | None = None,
                    extra: dict[str, Any] | None = None) -> Connection:
    """extra: more keyword arguments for can.Bus (from python-can's configuration).
    boot_flash: the loopback drive under its bootloader (hdc-boot on this flash file)."""
    if interface == LOOPBACK and boot_flash is not None:
        return _open_boot_loopback(boot_flash, scenario=scenario, store=store, speed=speed)
    if interface == LOOPBACK:
        from hil.bench.loopback import LoopbackBench, StoreError
        from hil.scenario import DEFAULT_SCENARIO
        lock = StoreLock(store) if store is not None else None   # before the drive reads it
        try:
            try:
                bench = LoopbackBench(scenario=scenario or DEFAULT_SCENARIO, store_path=store,
                                      speed=speed).start()
            except FileNotFoundError as e:
                raise ConnectionProblem("the loopback bench needs the native firmware "
                                        f"library: {e}") from e
            except StoreError as e:
                raise ConnectionProblem(str(e)) from e
        except BaseException:
            if lock is not None:      # no drive runs on the store: the next console may
                lock.release()
            raise
        where = f"store {store}" if store else "no parameter store"
        return Connection(bench.connect(), f"loopback bench (firmware in-process, {where})", bench,
                          store_lock=lock)
    if interface not in can.interfaces.VALID_INTERFACES:
        raise ConnectionProblem(f"no CAN interface {interface!r}: use one of "
                                f"{', '.join(interfaces())}")
    kwargs: dict[str, Any] = {**(extra or {}), "interface": interface}
    if channel is not None:
        kwargs["channel"] = channel
    if interface not in ("socketcan", "virtual"):
        kwargs["bitrate"] = bitrate   # a real adapter sets the bus speed; SocketCAN's is `ip link`
    try:
        bus = can.Bus(**kwargs)
    except can.CanInterfaceNotImplementedError as e:
        raise ConnectionProblem(f"python-can cannot use {interface!r} here: {e} (is its driver "
                                "or Python package installed?)") from e
    except OSError as e:
        if e.errno == errno.ENODEV or "No such device" in str(e):
            raise ConnectionProblem(
                f"no CAN device {channel!r}: for virtual CAN, `sudo ip link add dev {channel} type "
                f"vcan && sudo ip link set up {channel}`; for an adapter, check `ip link`") from e
        if e.errno in (errno.EAFNOSUPPORT, errno.EPROTONOSUPPORT):
            raise ConnectionProblem("this kernel has no SocketCAN (use --interface loopback, or "
                                    "`make hil-vcan`, which runs a VM with vcan)") from e
        raise ConnectionProblem(f"cannot open {interface} {channel}: {e}") from e
    except (can.CanError, ValueError) as e:
        raise ConnectionProblem(f"cannot open {interface} {channel}: {e}") from e
    return Connection(bus, f"{interface} {channel or ''}".strip())
