"""Fixtures of the protocol tests: the firmware library, the DBC and a host-side protocol."""
from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Any

import cffi
import pytest

import drivecore
from protocol.codec import Protocol, load_database

from . import cbuild


@dataclass(frozen=True)
class Lib:
    ffi: cffi.FFI
    lib: Any


@pytest.fixture(scope="session")
def fw(tmp_path_factory: pytest.TempPathFactory) -> Lib:
    """The product library (drivecore.load("f32"), built by `make native`).

    Only when it has not been built at all, the protocol code is compiled on its own so that
    the protocol can be tested while the control core does not build; a warning says so."""
    try:
        product = drivecore.load("f32")
        return Lib(product.ffi, product.lib)
    except FileNotFoundError as missing:
        warnings.warn(f"{missing}; testing a private build of firmware/protocol only")
    so, cdef = cbuild.build_shared(tmp_path_factory.mktemp("protocol_lib"))
    ffi = cffi.FFI()
    ffi.cdef(cdef)
    return Lib(ffi, ffi.dlopen(str(so)))


@pytest.fixture(scope="session")
def db():
    return load_database()


@pytest.fixture
def proto() -> Protocol:
    """A fresh host protocol: new E2E sender and receiver states."""
    return Protocol()
