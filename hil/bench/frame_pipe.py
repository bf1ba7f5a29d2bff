"""The host end of a frame pipe (firmware/ports/linux/frame_pipe.h) as a python-can bus.

A frame pipe is one end of `socketpair(AF_UNIX, SOCK_SEQPACKET)`; the other end is inherited by
hdc-boot / hdc-drive as `--interface fd:N`, the transport of the native drive on hosts without
SocketCAN. One record per frame, the host's `struct can_frame` (id, dlc, 3 pad, 8 data bytes:
python-can's own socketcan layout). When the process dies (a power cut: SIGKILL), the kernel
closes its end and this bus reads end-of-file: `closed` turns true and `recv` returns None from
then on, like a bus whose only other node went silent."""
from __future__ import annotations

import select
import socket
import struct
import time
from typing import Any

import can

RECORD = struct.Struct("=IB3x8s")        # struct can_frame on the host (16 bytes)
CAN_SFF_MASK = 0x7FF


def socketpair() -> tuple[socket.socket, socket.socket]:
    """(ours, theirs): `theirs` goes to the child (pass_fds), ours becomes a FramePipeBus."""
    return socket.socketpair(socket.AF_UNIX, socket.SOCK_SEQPACKET)


def encode(msg: can.Message) -> bytes:
    if msg.is_extended_id or msg.is_remote_frame or msg.is_fd or msg.is_error_frame:
        raise can.CanOperationError("a frame pipe carries classic 11-bit data frames only")
    if msg.dlc > 8 or len(msg.data) > 8:
        raise can.CanOperationError(f"a classic CAN frame has at most 8 data bytes, not {msg.dlc}")
    return RECORD.pack(msg.arbitration_id & CAN_SFF_MASK, msg.dlc, bytes(msg.data).ljust(8, b"\0"))


def decode(record: bytes) -> can.Message | None:
    """The frame in a record, or None for a record that is not a classic data frame."""
    if len(record) != RECORD.size:
        return None
    can_id, dlc, data = RECORD.unpack(record)
    if dlc > 8 or can_id & ~CAN_SFF_MASK:
        return None
    return can.Message(timestamp=time.time(), arbitration_id=can_id, is_extended_id=False,
                       dlc=dlc, data=data[:dlc], channel="frame-pipe")


class FramePipeBus(can.BusABC):
    """A python-can bus on our end of a frame pipe (blocking writes: the child drains its end)."""

    def __init__(self, channel: Any = None, *, sock: socket.socket, **kwargs: Any) -> None:
        self._sock = sock
        self.closed = False
        self.channel_info = f"frame pipe fd {sock.fileno()}"
        super().__init__(channel=channel, **kwargs)

    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        if self.closed:
            raise can.CanOperationError("the frame pipe is closed: its process has exited")
        try:
            self._sock.send(encode(msg))
        except (BrokenPipeError, ConnectionResetError) as e:
            self.closed = True
            raise can.CanOperationError("the frame pipe is closed: its process has exited") from e

    def _recv_internal(self, timeout: float | None) -> tuple[can.Message | None, bool]:
        if self.closed:
            if timeout:
                time.sleep(timeout)   # a silent bus, not a busy loop for the caller
            return None, False
        ready, _, _ = select.select([self._sock], [], [], timeout)
        if not ready:
            return None, False
        try:
            record = self._sock.recv(64)
        except (ConnectionResetError, OSError):
            record = b""
        if not record:
            self.closed = True       # the other end is gone (exit or SIGKILL)
            return None, False
        return decode(record), False

    def fileno(self) -> int:
        return self._sock.fileno()

    def shutdown(self) -> None:
        super().shutdown()
        self.closed = True
        self._sock.close()
