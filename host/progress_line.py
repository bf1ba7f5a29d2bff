"""A progress line that a terminal redraws in place, and that a pipe or a file never gets.

    line = ProgressLine(sys.stdout)
    line.show("recording run.blf: 1.2 of 5 s, 1,204 frames")   # at most 10 times a second
    line.clear()                                               # before the result is said

On a terminal each show() rewrites the one line (carriage return, erase line), clear() erases
it; on anything else (`hdcon record x.blf 5 > out.txt`, a script reading stdout) both do
nothing, so what a command prints as its result is all the output holds."""
from __future__ import annotations

import time
from collections.abc import Callable
from typing import TextIO

__all__ = ["ProgressLine"]

ERASE = "\r\x1b[2K"


class ProgressLine:
    def __init__(self, stream: TextIO, *, min_interval_s: float = 0.1,
                 clock: Callable[[], float] = time.monotonic) -> None:
        self.stream = stream
        self.tty = bool(getattr(stream, "isatty", lambda: False)())
        self.min_interval_s = min_interval_s
        self.clock = clock
        self._shown_at: float | None = None

    def show(self, text: str, *, force: bool = False) -> None:
        """Draw `text` as the line (a terminal only); skipped within min_interval_s of the
        last draw unless `force`."""
        if not self.tty:
            return
        now = self.clock()
        if not force and self._shown_at is not None \
                and now - self._shown_at < self.min_interval_s:
            return
        self._shown_at = now
        self.stream.write(ERASE + text)
        self.stream.flush()

    def clear(self) -> None:
        """Erase the line, if one was drawn."""
        if self.tty and self._shown_at is not None:
            self.stream.write(ERASE)
            self.stream.flush()
            self._shown_at = None
