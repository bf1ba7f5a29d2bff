"""A progress bar for the long runs of `make demo` and `make robustness`, redrawn in place
on a terminal and kept out of a pipe or a file (where it would be carriage-return noise in
the output a script reads).

    show = progress_bar("deadbeat", sys.stdout)        # paper: the bar, then "deadbeat done"
    show = progress_bar("payload 2 kg", sys.stderr, keep=False)  # robustness: erased after
    run_loopback(scenario, variant, progress=show)     # show(fraction) from 0.0 to 1.0
"""
from __future__ import annotations

from collections.abc import Callable
from typing import TextIO

__all__ = ["progress_bar", "BAR_WIDTH"]

BAR_WIDTH = 30
ERASE = "\r\x1b[2K"


def progress_bar(label: str, stream: TextIO, *, keep: bool = True) -> Callable[[float], None]:
    """show(fraction): on a terminal `label [####   ]  45.0 %` on one line, redrawn; at 1.0
    the line is ended (keep) or erased. On anything else nothing is drawn; with keep, one
    line `label done` at 1.0, so a log still says what ran."""
    tty = bool(getattr(stream, "isatty", lambda: False)())

    def show(fraction: float) -> None:
        fraction = min(max(fraction, 0.0), 1.0)
        done = fraction >= 1.0
        if tty:
            bar = "#" * int(fraction * BAR_WIDTH)
            stream.write(f"{ERASE}  {label:<13} [{bar:<{BAR_WIDTH}}] {fraction * 100:5.1f} %")
            if done:
                stream.write("\n" if keep else ERASE)
        elif done and keep:
            stream.write(f"  {label} done\n")
        stream.flush()
    return show
