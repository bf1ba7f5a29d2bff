"""A python-can bus whose other end is a function: each frame the client sends is handed to
`node`, and the frames it returns are what the client receives. recv() waits like a real bus
(a blocking queue), so can.Notifier's thread sleeps instead of spinning."""
from __future__ import annotations

import queue
from collections.abc import Callable
from typing import Any

import can

Node = Callable[[can.Message], list[can.Message]]


class DriveLink(can.BusABC):
    def __init__(self, node: Node, **kwargs: Any) -> None:
        self._node = node
        self._rx: queue.Queue[can.Message] = queue.Queue()
        self.channel_info = "drive link (tests)"
        super().__init__(channel="drive-link", **kwargs)

    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        for reply in self._node(msg):
            self._rx.put(reply)

    def _recv_internal(self, timeout: float | None) -> tuple[can.Message | None, bool]:
        try:
            return self._rx.get(timeout=timeout), False
        except queue.Empty:
            return None, False
