"""Recording the bus to a python-can log file: what the console's `record` and `run --record`
write, in a format the console (and python-can's can.LogReader) reads back.

    path = check_log_path(Path("out/run.blf"))     # before anything is recorded
    rec = LogRecorder(path)
    rec.write(msg)                                 # from any thread, in the order seen
    rec.stop()                                     # the file is complete only after this

The frames are written in the order the console saw them, each with a timestamp no earlier
than the frame before it. The console stamps the frames it sends itself after the bus took
them, while received frames carry the bus's stamp, so a received frame can come with an older
stamp than the one written before it. python-can's ASCWriter writes a frame older than the
log's first frame with its absolute Unix time (1.8e9 s) instead of one relative to the start,
and other tools take a log whose time goes backwards for a broken one: such a frame gets the
time of the frame before it, as the ASC writer's own documentation promises.
"""
from __future__ import annotations

import copy
import importlib.util
import threading
from pathlib import Path

import can

__all__ = ["RecordingRefused", "check_log_path", "log_suffix", "LogRecorder"]

# The writers a format needs beyond python-can, and what installs them.
EXTRA_PACKAGES = {".mf4": "asammdf"}


class RecordingRefused(ValueError):
    """The recording cannot be written where or as asked; the message says what to do."""


def log_suffix(path: Path) -> str:
    """The format suffix of a log path, lower case, a .gz compression suffix looked through."""
    suffixes = [s.lower() for s in path.suffixes]
    if len(suffixes) >= 2 and suffixes[-1] == ".gz":
        return suffixes[-2]
    return suffixes[-1] if suffixes else ""


def _readable_suffixes() -> tuple[str, ...]:
    from .bus_log import supported_suffixes
    return supported_suffixes()


def check_log_path(path: Path) -> Path:
    """The path, if a recording can go there and be read back; else RecordingRefused.

    Refused: a folder that does not exist (a typo must not create a tree of folders), a
    format python-can writes but cannot read back (.txt is a printout, not a log), and one
    whose writer needs a package that is not installed."""
    suffix = log_suffix(path)
    readable = _readable_suffixes()
    if suffix not in readable:
        what = f"{suffix} files" if suffix else "a file without a suffix"
        extra = (" (python-can writes .txt as a printout for people: no reader takes it back)"
                 if suffix == ".txt" else "")
        raise RecordingRefused(f"{path}: cannot record {what}{extra}; record to one of "
                               f"{', '.join(readable)} (e.g. {path.with_suffix('.blf')}), which "
                               "`plotlog` and `compare` read back")
    package = EXTRA_PACKAGES.get(suffix)
    if package is not None and importlib.util.find_spec(package) is None:
        raise RecordingRefused(f"{path}: python-can writes {suffix} logs with the {package} "
                               f"package, which is not installed: `make venv` installs it "
                               f"(or pip install {package})")
    folder = path.parent
    if not folder.is_dir():
        raise RecordingRefused(f"{path}: the folder {str(folder)!r} does not exist: create it "
                               f"(mkdir -p {folder}) or record somewhere else")
    return path


class LogRecorder:
    """One open log file; write() may be called from any thread."""

    def __init__(self, path: Path) -> None:
        self.path = check_log_path(path)
        try:
            self._logger = can.Logger(str(path))
        except ImportError as e:     # a writer's package that is there but broken
            raise RecordingRefused(f"{path}: the {log_suffix(path)} writer cannot load: {e}; "
                                   "`make venv` installs what it needs") from None
        self._lock = threading.Lock()
        self._last: float | None = None
        self.frames = 0
        self.stopped = False

    def write(self, msg: can.Message) -> None:
        with self._lock:
            if self.stopped:
                return
            if self._last is not None and not msg.timestamp >= self._last:
                msg = copy.copy(msg)
                msg.timestamp = self._last
            self._last = msg.timestamp
            self._logger.on_message_received(msg)
            self.frames += 1

    def stop(self) -> int:
        """Close the file (the writer's last block and index go in now); returns its size."""
        with self._lock:
            if not self.stopped:
                self.stopped = True
                self._logger.stop()
        return self.path.stat().st_size
