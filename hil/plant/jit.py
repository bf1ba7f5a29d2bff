"""How the plant's model functions are compiled: numba, nopython, cached under build/numba-cache/.

One model, compiled: ``kernel`` compiles the very functions the tests validate; their plain-
Python execution stays available as ``f.py_func`` (tests/hil/test_hil_compiled.py runs both and
compares them bit for bit).  No fastmath: numba then keeps IEEE double operations in source
order and never contracts ``a*b + c`` into an FMA, and ``math.sin``/``math.cos`` call the same
libm as CPython, so the compiled kernels give CPython's results bit for bit.  (``math.hypot`` is
the one exception: numba calls libm's ``hypot``, CPython its own algorithm; hil.plant.surface
therefore carries CPython's.)  ``error_model="numpy"``: a division by zero gives inf/nan instead
of raising inside the kernel; the kernels check finiteness and return a status code that the
Python side turns into an error that tells the user what to do.

Cache.  numba keys a cached function on the stamp (mtime, size) of *its own* source file, not on
the files of the functions it calls: the contact kernel (contact_plant.py) compiles the surface
geometry (surface.py) into itself, so editing surface.py alone would let a stale kernel load.
The cache directory is therefore named after a hash of the content of every kernel source file
and of the Python, numba and llvmlite versions: any edit, checkout or upgrade gets a fresh
directory (and a recompilation), a stale cache is never found.  numba further keys each entry on
the CPU (name and features), so a VM sharing the checkout compiles its own entries.  The
directory is ``<repo>/build/numba-cache/<hash>`` (created on first use: a fresh clone, CI as
root, the VM's writable 9p checkout), else, for an installed copy, the user's cache directory;
if neither is writable the kernels are compiled in every process (slower start, same results).
Compilation is lazy: the first ContactPlant compiles its kernels, about 2 s with an empty cache
on the development machine, then saves them; later processes load them in about 0.2 s (plus
0.3 s to import numba).  A new CPU (the TCG VM of hil.bench.vm) compiles once for itself.
"""
from __future__ import annotations

import hashlib
import os
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

import llvmlite
import numba
import numba.core.config

__all__ = ["kernel", "CACHE_DIR"]

F = TypeVar("F", bound=Callable[..., Any])

_HERE = Path(__file__).resolve().parent
# every file holding functions compiled with `kernel` (they call each other)
KERNEL_SOURCES = ("jit.py", "surface.py", "contact_plant.py")


def _source_hash() -> str:
    h = hashlib.sha256()
    h.update(f"{sys.version}|numba {numba.__version__}|llvmlite {llvmlite.__version__}".encode())
    for name in KERNEL_SOURCES:
        h.update(name.encode())
        h.update((_HERE / name).read_bytes())
    return h.hexdigest()[:16]


def _writable_dir(path: Path) -> bool:
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError:
        return False
    return os.access(path, os.W_OK | os.X_OK)


def _cache_dir() -> Path | None:
    key = _source_hash()
    repo = _HERE.parents[1]
    candidates = []
    if (repo / "pyproject.toml").is_file():                 # a checkout: keep it with the build
        candidates.append(repo / "build" / "numba-cache" / key)
    user = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    candidates.append(user / "hybrid-drive" / "numba-cache" / key)
    for path in candidates:
        if _writable_dir(path):
            return path
    return None


CACHE_DIR: Path | None = _cache_dir()


def kernel(func: F) -> F:
    """Compile ``func`` with numba (nopython, no fastmath, numpy error model), cached in
    CACHE_DIR.  The plain function stays available as ``.py_func``."""
    if CACHE_DIR is None:
        return numba.njit(cache=False, error_model="numpy")(func)  # type: ignore[no-any-return]
    # numba reads CACHE_DIR when the dispatcher is created: set it for our functions only
    saved = numba.core.config.CACHE_DIR
    numba.core.config.CACHE_DIR = str(CACHE_DIR)
    try:
        return numba.njit(cache=True, error_model="numpy")(func)  # type: ignore[no-any-return]
    finally:
        numba.core.config.CACHE_DIR = saved
