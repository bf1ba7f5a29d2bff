"""The generated C code: reproducible from the DBC, warning-free, no dynamic allocation."""
from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path

import cffi
import pytest

from . import cbuild


def test_regeneration_is_byte_identical(tmp_path: Path) -> None:
    subprocess.run([sys.executable, str(cbuild.REPO / "protocol" / "generate_c.py"),
                    "--out", str(tmp_path)], check=True, capture_output=True)
    fresh = sorted(p.name for p in tmp_path.iterdir())
    committed = sorted(p.name for p in cbuild.GENERATED.iterdir())
    assert fresh == committed == ["hdc_can.c", "hdc_can.h", "hdc_can_e2e.c", "hdc_can_e2e.h"]
    for name in fresh:
        assert (tmp_path / name).read_bytes() == (cbuild.GENERATED / name).read_bytes(), \
            f"firmware/protocol/generated/{name} differs from the DBC: run protocol/generate_c.py"


@pytest.mark.parametrize("opt", ["-O0", "-O2", "-Os"])
def test_native_build_is_warning_free(tmp_path: Path, opt: str) -> None:
    assert cbuild.compile_objects("gcc", [opt], tmp_path) == []


def test_cortex_m4f_build_is_warning_free(tmp_path: Path) -> None:
    if shutil.which("arm-none-eabi-gcc") is None:
        pytest.skip("arm-none-eabi-gcc is not installed (apt-get install gcc-arm-none-eabi)")
    assert cbuild.compile_objects("arm-none-eabi-gcc", cbuild.ARM, tmp_path) == []


def test_no_dynamic_allocation() -> None:
    pattern = re.compile(r"\b(malloc|calloc|realloc|free)\s*\(")
    for path in [*cbuild.PROTO.glob("*.[ch]"), *cbuild.GENERATED.glob("*.[ch]")]:
        assert not pattern.search(path.read_text()), path


def test_headers_parse_as_cffi_declarations(tmp_path: Path) -> None:
    _, cdef = cbuild.build_shared(tmp_path)
    ffi = cffi.FFI()
    ffi.cdef(cdef)  # raises on inline bodies or constructs cffi cannot read
    assert ffi.sizeof("hdc_e2e_p02_rx_state_t") > 0
    assert ffi.sizeof("struct hdc_can_torque_cmd_t") > 0


def test_product_api_header_includes_the_protocol() -> None:
    api = (cbuild.REPO / "firmware" / "ports" / "cffi" / "hdc_api.h").read_text()
    for header in cbuild.HEADERS:
        assert f'#include "{header}"' in api
