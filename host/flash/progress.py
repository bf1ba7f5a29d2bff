"""The text progress bar of a download: one line redrawn on a terminal, a line per 10 %
elsewhere (a pipe, a log), so a script's output stays readable."""
from __future__ import annotations

from typing import TextIO


class TextProgress:
    """progress(done, total) for host.flash.flasher.Flasher."""

    def __init__(self, out: TextIO, *, label: str = "flash", width: int = 40) -> None:
        self.out = out
        self.label = label
        self.width = width
        self.tty = bool(getattr(out, "isatty", lambda: False)())
        self._tenth = -1

    def __call__(self, done: int, total: int) -> None:
        frac = done / total if total else 1.0
        text = f"{frac * 100:5.1f} %  {done:,}/{total:,} B"
        if self.tty:
            fill = int(frac * self.width)
            self.out.write(f"\r  {self.label} [{'█' * fill}{'░' * (self.width - fill)}] {text}")
            if done >= total:
                self.out.write("\n")
        elif int(frac * 10) != self._tenth:
            self._tenth = int(frac * 10)
            self.out.write(f"  {self.label} {text}\n")
        self.out.flush()
