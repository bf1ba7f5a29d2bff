"""A synchronous in-process python-can bus: the loopback lockstep's wire.

The lockstep bench and the in-process drive share one thread. python-can's `virtual`
interface would put a deep copy of every frame in a queue and wake the drive's thread for
it: a thread hand-off and a copy per frame, which was most of the bench's host time. Here the
frame is handed to the node on the other end inside `send()`, and the node's answers wait in
this end's receive queue, in the order the node sent them.

Nothing can arrive later: the only other end runs inside `send()`. So `recv()` returns the
next queued frame or None at once, whatever the timeout: a drive that did not answer is known
to have not answered, with no wall-clock wait (the lockstep stays independent of the
machine's speed).

Frames stay real `can.Message` objects; they are shared, not copied, so a node must not keep
and mutate a frame it was given (the in-process drive copies the bytes into the firmware's
own frame struct).
"""
from __future__ import annotations

from collections import deque
from typing import Any, Protocol

import can


class CanNode(Protocol):
    """Something on the bus that answers each received frame with the frames it sends."""

    def handle(self, msg: can.Message) -> list[can.Message]: ...


class SynchronousBus(can.BusABC):
    """One end of a two-node bus whose other node is called synchronously."""

    def __init__(self, node: CanNode, channel: str = "synchronous", **kwargs: Any) -> None:
        self._node = node
        self._rx: deque[can.Message] = deque()
        self.channel_info = f"synchronous in-process bus to {type(node).__name__}"
        super().__init__(channel=channel, **kwargs)

    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        self._rx.extend(self._node.handle(msg))

    def _recv_internal(self, timeout: float | None) -> tuple[can.Message | None, bool]:
        return (self._rx.popleft() if self._rx else None), False

    def recv(self, timeout: float | None = None) -> can.Message | None:
        """The next frame the node sent that passes the filters, or None: never waits."""
        while self._rx:
            msg = self._rx.popleft()
            if self._matches_filters(msg):
                return msg
        return None

    @property
    def pending(self) -> int:
        """Frames received and not read yet."""
        return len(self._rx)

    def shutdown(self) -> None:
        self._rx.clear()
        super().shutdown()
