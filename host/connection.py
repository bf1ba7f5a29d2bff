"""Opening the console's CAN bus: any python-can interface, or the built-in loopback bench
(the drive firmware and the emulated arm in this process: a laptop with no CAN at all).

Every failure becomes a ConnectionProblem whose message says what to check."""
from __future__ import annotations

import errno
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

    def close(self) -> None:
        try:
            self.bus.shutdown()
        finally:
            if self.bench is not None:
                self.bench.stop()


def interfaces() -> list[str]:
    return sorted(set(can.interfaces.VALID_INTERFACES) | {LOOPBACK})


def open_connection(interface: str, channel: str | None, *, bitrate: int = 1_000_000,
                    scenario: Path | None = None, store: Path | None = None,
                    speed: float = 1.0) -> Connection:
    if interface == LOOPBACK:
        from hil.bench.loopback import LoopbackBench, StoreError
        from hil.scenario import DEFAULT_SCENARIO
        try:
            bench = LoopbackBench(scenario=scenario or DEFAULT_SCENARIO, store_path=store,
                                  speed=speed).start()
        except FileNotFoundError as e:
            raise ConnectionProblem(f"the loopback bench needs the native firmware library: {e}") from e
        except StoreError as e:
            raise ConnectionProblem(str(e)) from e
        where = f"store {store}" if store else "no parameter store"
        return Connection(bench.connect(), f"loopback bench (firmware in-process, {where})", bench)
    if interface not in can.interfaces.VALID_INTERFACES:
        raise ConnectionProblem(f"no CAN interface {interface!r}: use one of "
                                f"{', '.join(interfaces())}")
    kwargs: dict[str, Any] = {"interface": interface}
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
