"""The tester's end of the drive's diagnostic link: a udsoncan Client over ISO-TP on CAN.

Ids and framing are the drive's (docs/design/flash_over_can.md 4.1): requests on 0x7E0,
answers on 0x7E8, functional requests on 0x7DF, normal 11-bit addressing, every frame padded
to 8 bytes with 0xAA. Three ways to the bus:

- `can_stack(bus, notifier)`: python can-isotp. With a `can.Notifier` that already reads the
  bus (host/drive_client.py has one) it is a NotifierBasedCanStack, since a second `bus.recv`
  reader would steal frames; without one, a CanStack that reads the bus itself.
- `socket_connection(interface)`: the kernel's can-isotp (Linux, `modprobe can-isotp`), an
  implementation independent of python can-isotp that also checks the drive's padding
  (CHK_PAD_LEN | CHK_PAD_DATA): the VM's cross-check.

Timing: P2/P2* come from the drive's DiagnosticSessionControl answer (`use_server_timing`,
50 ms / 5 s); the request timeout is generous (30 s). A tester on a loaded host or in a VM
under TCG (10-50x slower) may not see an answer within the drive's 50 ms though the drive kept
it: `server_timing=False` waits P2 1 s / P2* 10 s instead (the drive's 0x78 still extends it).

    with uds_link.open_client(bus, notifier, service_key=key) as client:
        client.change_session(udsoncan.services.DiagnosticSessionControl.Session.programmingSession)
        client.unlock_security_access(1)
"""
from __future__ import annotations

import contextlib
import copy
import logging
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any, cast

import can
import isotp
from cryptography.hazmat.primitives.asymmetric.ed25519 import Ed25519PrivateKey
from udsoncan.client import Client
from udsoncan.configs import default_client_config
from udsoncan.connections import BaseConnection, IsoTPSocketConnection, PythonIsoTpConnection
from udsoncan.typing import ClientConfig

from . import dids, security

# udsoncan and can-isotp log every timeout and refusal as a warning; the flasher reports each
# as a FlashError that names the step, so by default they are not printed twice (Python's
# last-resort handler). An application that configures logging still gets them.
for _name in ("UdsClient", "Connection", "isotp"):
    logging.getLogger(_name).addHandler(logging.NullHandler())

PADDING = 0xAA
REQUEST_TIMEOUT_S = 30.0


@dataclass(frozen=True)
class DiagnosticIds:
    """One drive's ids; node n of a later multi-drive bus: 0x7E0 + n / 0x7E8 + n (n < 8)."""
    physical: int = 0x7E0
    response: int = 0x7E8
    functional: int = 0x7DF

    @classmethod
    def node(cls, n: int) -> DiagnosticIds:
        if not 0 <= n < 8:
            raise ValueError(f"diagnostic node {n}: ISO 15765-4 has nodes 0..7")
        return cls(0x7E0 + n, 0x7E8 + n, 0x7DF)


DRIVE = DiagnosticIds()


def isotp_params(**overrides: Any) -> dict[str, Any]:
    """can-isotp parameters for the drive: padding 0xAA (can-isotp's default is none), no
    block limit and no separation time in our flow control, 1 s N_Bs / N_Cr."""
    params: dict[str, Any] = {
        "tx_padding": PADDING,
        "blocksize": 0,
        "stmin": 0,
        "rx_flowcontrol_timeout": 1000,
        "rx_consecutive_frame_timeout": 1000,
        "max_frame_size": 4095,
        "tx_data_length": 8,
    }
    params.update(overrides)
    return params


def physical_address(ids: DiagnosticIds = DRIVE) -> isotp.Address:
    return isotp.Address(isotp.AddressingMode.Normal_11bits, txid=ids.physical, rxid=ids.response)


def functional_address(ids: DiagnosticIds = DRIVE) -> isotp.AsymmetricAddress:
    """Requests to 0x7DF (single frames: TesterPresent, RDBI, DSC), answers from 0x7E8."""
    return isotp.AsymmetricAddress(
        tx_addr=isotp.Address(isotp.AddressingMode.Normal_11bits, txid=ids.functional, tx_only=True),
        rx_addr=isotp.Address(isotp.AddressingMode.Normal_11bits, rxid=ids.response, rx_only=True))


def can_stack(bus: can.BusABC, notifier: can.Notifier | None = None, *,
              ids: DiagnosticIds = DRIVE, functional: bool = False,
              params: dict[str, Any] | None = None) -> isotp.TransportLayer:
    """python can-isotp on a python-can bus (see the module doc for which stack)."""
    address = functional_address(ids) if functional else physical_address(ids)
    p = isotp_params(**(params or {}))
    if notifier is not None:
        return isotp.NotifierBasedCanStack(bus, notifier, address=address, params=p)
    return isotp.CanStack(bus, address=address, params=p)


def connection(bus: can.BusABC, notifier: can.Notifier | None = None, *,
               ids: DiagnosticIds = DRIVE, params: dict[str, Any] | None = None) -> PythonIsoTpConnection:
    return PythonIsoTpConnection(can_stack(bus, notifier, ids=ids, params=params))


def kernel_socket(*, bs: int = 0, stmin: int = 0) -> isotp.socket:
    """The kernel's ISO-TP socket, padding 0xAA both ways and checked on reception."""
    try:
        sock = isotp.socket(timeout=0.1)
    except Exception as exc:   # no CAN_ISOTP in this Python or kernel
        raise ConnectionError(
            "no kernel ISO-TP socket here: it needs Linux with the can-isotp module "
            "(`sudo modprobe can-isotp`, in mainline since 5.10); use can_stack() instead") from exc
    sock.set_opts(txpad=PADDING, rxpad=PADDING,
                  optflag=isotp.socket.flags.CHK_PAD_LEN | isotp.socket.flags.CHK_PAD_DATA)
    sock.set_fc_opts(bs=bs, stmin=stmin)
    return sock


def socket_connection(interface: str, *, ids: DiagnosticIds = DRIVE) -> IsoTPSocketConnection:
    return IsoTPSocketConnection(interface, address=physical_address(ids), tpsock=kernel_socket())


def client_config(*, service_key: Ed25519PrivateKey | None = None,
                  request_timeout: float = REQUEST_TIMEOUT_S, server_timing: bool = True) -> ClientConfig:
    """udsoncan's defaults plus the drive's DIDs, the unlock algorithm and generous timeouts;
    P2/P2* are taken from the drive's session answer unless server_timing is False."""
    config = cast(ClientConfig, copy.deepcopy(dict(default_client_config)))
    config["data_identifiers"] = dict(dids.DATA_IDENTIFIERS)
    config["security_algo"] = security.security_algo
    config["security_algo_params"] = service_key
    config["request_timeout"] = request_timeout
    config["use_server_timing"] = server_timing
    config["p2_timeout"] = 1.0
    config["p2_star_timeout"] = 10.0
    return config


@contextlib.contextmanager
def open_connection_client(conn: BaseConnection, *, service_key: Ed25519PrivateKey | None = None,
                           request_timeout: float = REQUEST_TIMEOUT_S,
                           server_timing: bool = True) -> Iterator[Client]:
    with Client(conn, config=client_config(service_key=service_key, request_timeout=request_timeout,
                                           server_timing=server_timing)) as client:
        yield client


@contextlib.contextmanager
def open_client(bus: can.BusABC, notifier: can.Notifier | None = None, *,
                ids: DiagnosticIds = DRIVE, service_key: Ed25519PrivateKey | None = None,
                request_timeout: float = REQUEST_TIMEOUT_S, server_timing: bool = True,
                params: dict[str, Any] | None = None) -> Iterator[Client]:
    """A udsoncan Client on python can-isotp, opened and closed around the block."""
    with open_connection_client(connection(bus, notifier, ids=ids, params=params),
                                service_key=service_key, request_timeout=request_timeout,
                                server_timing=server_timing) as client:
        yield client


@contextlib.contextmanager
def open_socket_client(interface: str, *, ids: DiagnosticIds = DRIVE,
                       service_key: Ed25519PrivateKey | None = None,
                       request_timeout: float = REQUEST_TIMEOUT_S,
                       server_timing: bool = True) -> Iterator[Client]:
    """A udsoncan Client on the kernel's ISO-TP socket (the VM's cross-check)."""
    with open_connection_client(socket_connection(interface, ids=ids), service_key=service_key,
                                request_timeout=request_timeout, server_timing=server_timing) as client:
        yield client


def send_functional(bus: can.BusABC, payload: bytes, notifier: can.Notifier | None = None, *,
                    ids: DiagnosticIds = DRIVE, timeout_s: float = 2.0) -> None:
    """One functional request (a single frame on 0x7DF), e.g. b"\\x3e\\x80", the keep-alive
    that wants no answer. Answers, if any, are not read here."""
    if not 1 <= len(payload) <= 7:
        raise ValueError("a functional request is one single frame: 1..7 bytes")
    stack = can_stack(bus, notifier, ids=ids, functional=True, params={"blocking_send": True})
    stack.start()
    try:
        stack.send(payload, target_address_type=isotp.TargetAddressType.Functional,
                   send_timeout=timeout_s)
    finally:
        stack.stop()
