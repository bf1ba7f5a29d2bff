"""python-can, with its MF4 support loaded only when an MF4 log is first opened.

python-can imports asammdf (and with it pandas) the moment `can` is imported, for its
MF4Writer and MF4Reader: 0.4 s of a one-shot `hdcon get rho1` that never touches an MF4 file
(about a third of the call). `import_can()` imports python-can with asammdf held back, and
puts in python-can's writer and reader tables (and can.MF4Writer, can.MF4Reader) subclasses
that import asammdf, re-run python-can's can.io.mf4 with it, and then are python-can's own
classes: `can.Logger("x.mf4")` and `can.LogReader("x.mf4")` work as before.

It only acts when python-can is not imported yet (the console's own process); anywhere else
it leaves python-can as it is."""
from __future__ import annotations

import importlib
import importlib.util
import sys
import threading
from typing import Any

__all__ = ["import_can", "load_mf4_support"]

_lock = threading.Lock()
_deferred = False


def load_mf4_support() -> None:
    """Import asammdf and re-run can.io.mf4 with it (once; no-op when it had it already)."""
    global _deferred
    with _lock:
        if not _deferred:
            return
        import can.io.mf4 as mf4
        if importlib.util.find_spec("asammdf") is not None:
            importlib.reload(mf4)       # same module dict: the held-back classes see asammdf
        _deferred = False


def _on_demand(base: type) -> type:
    class OnDemand(base):  # type: ignore[valid-type, misc]
        def __init__(self, *args: Any, **kwargs: Any) -> None:
            load_mf4_support()
            super().__init__(*args, **kwargs)
    OnDemand.__name__ = OnDemand.__qualname__ = base.__name__
    OnDemand.__doc__ = base.__doc__
    return OnDemand


def import_can() -> None:
    """Import python-can without asammdf if nothing has imported it yet."""
    global _deferred
    if "can" in sys.modules or "asammdf" in sys.modules:
        return
    sys.modules["asammdf"] = None  # type: ignore[assignment]   # ImportError inside python-can
    try:
        import can
        import can.io.logger
        import can.io.player
    finally:
        del sys.modules["asammdf"]
    _deferred = True
    writer, reader = _on_demand(can.io.mf4.MF4Writer), _on_demand(can.io.mf4.MF4Reader)
    can.io.logger.MESSAGE_WRITERS[".mf4"] = writer
    can.io.player.MESSAGE_READERS[".mf4"] = reader
    for module in (can, can.io):
        module.MF4Writer, module.MF4Reader = writer, reader
