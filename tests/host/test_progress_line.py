"""host.progress_line: redrawn in place on a terminal, throttled, and absent from a pipe."""
from __future__ import annotations

import io

from host.progress_line import ERASE, ProgressLine


class Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_a_terminal_line_is_redrawn_throttled_and_erased():
    now = [0.0]
    out = Terminal()
    line = ProgressLine(out, min_interval_s=0.1, clock=lambda: now[0])
    line.show("a")
    now[0] = 0.05
    line.show("b")                       # within 0.1 s of "a": skipped
    line.show("c", force=True)           # ... unless forced (the last, 100 %)
    now[0] = 0.2
    line.show("d")
    line.clear()
    assert out.getvalue() == f"{ERASE}a{ERASE}c{ERASE}d{ERASE}"
    line.clear()                         # nothing drawn since: nothing to erase
    assert out.getvalue().endswith(f"d{ERASE}")


def test_a_pipe_gets_nothing():
    out = io.StringIO()
    line = ProgressLine(out)
    line.show("recording x.blf: 1.0 of 2 s", force=True)
    line.clear()
    assert out.getvalue() == ""
