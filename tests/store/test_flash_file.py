"""The Linux port's file-backed medium (firmware/ports/linux/flash_file.c) under the store:
compiled here with the Makefile's warning flags into a small private library of its own (so
it is tested with exactly these flags whatever the product build does), then driven through
cffi, across reopens, processes and killed processes."""
from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import textwrap
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cffi
import pytest

import drivecore

from .medium import RamMedium, encode_copy, load, pattern, save

REPO = Path(__file__).resolve().parents[2]
STORE = REPO / "firmware" / "store"
LINUX = REPO / "firmware" / "ports" / "linux"
CDEF_INCLUDE = REPO / "firmware" / "ports" / "cffi" / "cdef_include"
WARN = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-Wshadow",
        "-Wstrict-prototypes", "-Wmissing-prototypes", "-Wvla", "-Wcast-qual",
        "-Wdouble-promotion", "-Wundef"]
ARM = ["-mcpu=cortex-m4", "-mfpu=fpv4-sp-d16", "-mfloat-abi=hard", "-mthumb", "-O2",
       "-ffp-contract=off", "-fno-math-errno"]

PAGE, PAGES = 2048, 2       # the STM32G474's page; one page per slot
OK, E_RANGE, E_ALIGN, E_NOT_ERASED = 0, -1, -2, -3


@dataclass(frozen=True)
class FileLib:
    ffi: cffi.FFI
    lib: Any
    so: Path
    cdef: str


@pytest.fixture(scope="module")
def flib(tmp_path_factory: pytest.TempPathFactory) -> FileLib:
    out = tmp_path_factory.mktemp("flash_file")
    so = out / "libhdc_flash_file.so"
    subprocess.run(["gcc", *WARN, "-O2", "-fPIC", "-shared", f"-I{STORE}", f"-I{LINUX}",
                    str(LINUX / "flash_file.c"), str(STORE / "param_store.c"), str(STORE / "crc32.c"),
                    "-o", str(so)],
                   check=True)
    api = out / "api.h"
    api.write_text('#include "flash.h"\n#include "param_store.h"\n#include "flash_file.h"\n')
    cdef = subprocess.run(["gcc", "-E", "-P", "-nostdinc", f"-I{CDEF_INCLUDE}", f"-I{STORE}",
                           f"-I{LINUX}", str(api)], check=True, capture_output=True,
                          text=True).stdout
    ffi = cffi.FFI()
    ffi.cdef(cdef)
    return FileLib(ffi, ffi.dlopen(str(so)), so, cdef)


class FileMedium:
    def __init__(self, f: FileLib, path: Path, page_size: int = PAGE, page_count: int = PAGES
                 ) -> None:
        self.f = f
        self.ff = f.ffi.new("hdc_flash_file *")
        self.flash = f.ffi.new("hdc_flash *")
        self.rc = int(f.lib.hdc_flash_file_open(self.ff, self.flash, str(path).encode(),
                                                page_size, page_count))

    def close(self) -> None:
        self.f.lib.hdc_flash_file_close(self.ff)

    def save(self, payload: bytes) -> int:
        buf = self.f.ffi.new("uint8_t[]", max(1, len(payload)))
        self.f.ffi.memmove(buf, payload, len(payload))
        return int(self.f.lib.hdc_store_save(self.flash, buf, len(payload)))

    def load(self) -> tuple[int, bytes, int]:
        ffi = self.f.ffi
        buf = ffi.new("uint8_t[]", 1024)
        n = ffi.new("uint32_t *")
        seq = ffi.new("uint32_t *")
        st = int(self.f.lib.hdc_store_load(self.flash, buf, 1024, n, seq))
        return st, bytes(ffi.buffer(buf, n[0])), int(seq[0])

    def program(self, offset: int, data: bytes) -> int:
        buf = self.f.ffi.new("uint8_t[]", max(1, len(data)))
        self.f.ffi.memmove(buf, data, len(data))
        return int(self.flash.ops.program(self.flash.ctx, offset, buf, len(data)))


def test_a_new_file_is_created_erased_and_whole(flib: FileLib, tmp_path: Path) -> None:
    path = tmp_path / "store.bin"
    m = FileMedium(flib, path)
    assert m.rc == OK
    assert (m.flash.page_size, m.flash.page_count, m.flash.write_unit) == (PAGE, PAGES, 8)
    assert path.read_bytes() == b"\xff" * (PAGE * PAGES)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["store.bin"]   # no .new left over
    st, _, _ = m.load()
    assert st == 1                                                      # HDC_STORE_EMPTY
    m.close()
    m.close()                                                           # idempotent


def test_save_load_and_reopen(flib: FileLib, tmp_path: Path) -> None:
    path = tmp_path / "store.bin"
    m = FileMedium(flib, path)
    first, second = pattern(300, 1), pattern(1024, 2)
    assert m.save(first) == 0 and m.save(second) == 0
    assert m.load() == (0, second, 2)
    m.close()
    again = FileMedium(flib, path)           # a fresh medium state on the same file
    assert again.rc == OK
    assert again.load() == (0, second, 2)
    assert again.save(b"third") == 0        # goes over slot A, the older copy
    assert again.load() == (0, b"third", 3)
    again.close()
    img = path.read_bytes()
    third = encode_copy(3, b"third", 8)
    assert img[:len(third)] == third


def test_the_file_holds_the_same_bytes_as_the_ram_medium(flib: FileLib, tmp_path: Path) -> None:
    """Same geometry, same saves, same image: a store file is a flash image."""
    fw = drivecore.load("f32")
    ram = RamMedium(fw, PAGE, PAGES, 8)
    m = FileMedium(flib, tmp_path / "store.bin")
    for k, n in enumerate((10, 700, 0, 1024, 33)):
        assert m.save(pattern(n, k)) == 0 and ram.save(pattern(n, k)) == 0
    m.close()
    assert (tmp_path / "store.bin").read_bytes() == ram.image()


def test_another_process_loads_what_this_one_saved(flib: FileLib, tmp_path: Path) -> None:
    path = tmp_path / "store.bin"
    m = FileMedium(flib, path)
    payload = pattern(500, 7)
    assert m.save(b"older") == 0 and m.save(payload) == 0
    m.close()
    (tmp_path / "cdef.h").write_text(flib.cdef)
    script = textwrap.dedent(f"""
        import cffi, sys
        ffi = cffi.FFI()
        ffi.cdef(open({str(tmp_path / 'cdef.h')!r}).read())
        lib = ffi.dlopen({str(flib.so)!r})
        ff = ffi.new("hdc_flash_file *"); flash = ffi.new("hdc_flash *")
        assert lib.hdc_flash_file_open(ff, flash, {str(path)!r}.encode(), {PAGE}, {PAGES}) == 0
        buf = ffi.new("uint8_t[]", 1024); n = ffi.new("uint32_t *"); s = ffi.new("uint32_t *")
        st = lib.hdc_store_load(flash, buf, 1024, n, s)
        sys.stdout.write(f"{{st}} {{s[0]}} " + bytes(ffi.buffer(buf, n[0])).hex())
        lib.hdc_flash_file_close(ff)
    """)
    out = subprocess.run([sys.executable, "-c", script], check=True, capture_output=True,
                         text=True).stdout
    assert out == f"0 2 {payload.hex()}"


@pytest.mark.parametrize("size", [0, PAGE * PAGES - 1, PAGE * PAGES + 8, PAGE])
def test_an_existing_file_of_the_wrong_size_is_refused_and_left_alone(
        flib: FileLib, tmp_path: Path, size: int) -> None:
    path = tmp_path / "store.bin"
    content = bytes((i * 13) & 0xFF for i in range(size))
    path.write_bytes(content)
    m = FileMedium(flib, path)
    assert m.rc == E_RANGE
    assert path.read_bytes() == content


def test_a_directory_or_an_unusable_geometry_is_refused(flib: FileLib, tmp_path: Path) -> None:
    assert FileMedium(flib, tmp_path).rc == E_RANGE                    # not a regular file
    assert FileMedium(flib, tmp_path / "a", 0, 2).rc == E_RANGE
    assert FileMedium(flib, tmp_path / "b", 2044, 2).rc == E_RANGE      # not whole 8-byte units
    assert FileMedium(flib, tmp_path / "c", 1 << 20, 1 << 12).rc == E_RANGE   # 4 GiB
    assert FileMedium(flib, tmp_path / "missing" / "d").rc == -4        # cannot create: E_IO
    assert sorted(p.name for p in tmp_path.iterdir()) == []


def test_the_file_keeps_nor_semantics(flib: FileLib, tmp_path: Path) -> None:
    path = tmp_path / "store.bin"
    m = FileMedium(flib, path)
    assert m.program(8, b"\x01" * 8) == OK
    assert m.program(8, b"\x00" * 8) == E_NOT_ERASED
    before = path.read_bytes()
    assert m.program(0, b"\x02" * 16) == E_NOT_ERASED          # second unit programmed
    assert path.read_bytes() == before                           # nothing written
    assert m.program(4, b"\x00" * 8) == E_ALIGN
    assert m.program(0, b"\x00" * 12) == E_ALIGN
    assert m.program(PAGE * PAGES - 8, b"\x00" * 16) == E_RANGE
    assert int(m.flash.ops.erase_page(m.flash.ctx, PAGES)) == E_RANGE
    assert int(m.flash.ops.erase_page(m.flash.ctx, 0)) == OK
    assert path.read_bytes()[:PAGE] == b"\xff" * PAGE
    m.close()


def test_a_closed_medium_fails_cleanly(flib: FileLib, tmp_path: Path) -> None:
    m = FileMedium(flib, tmp_path / "store.bin")
    assert m.save(b"x") == 0
    m.close()
    assert m.save(b"y") == 3                                      # HDC_STORE_E_IO
    assert m.load()[0] == 3


def _child_script(flib: FileLib, cdef_path: Path, path: Path, body: str) -> str:
    return textwrap.dedent(f"""
        import cffi, sys
        ffi = cffi.FFI()
        ffi.cdef(open({str(cdef_path)!r}).read())
        lib = ffi.dlopen({str(flib.so)!r})
        ff = ffi.new("hdc_flash_file *"); flash = ffi.new("hdc_flash *")
        assert lib.hdc_flash_file_open(ff, flash, {str(path)!r}.encode(), {PAGE}, {PAGES}) == 0
    """) + textwrap.dedent(body)


def test_a_process_killed_mid_save_leaves_a_whole_set(flib: FileLib, tmp_path: Path) -> None:
    """kill -9 at arbitrary moments of a stream of saves: the file always loads as one whole
    set (never a mix, never empty), each save's payload being a function of its sequence."""
    path = tmp_path / "store.bin"
    cdef_path = tmp_path / "cdef.h"
    cdef_path.write_text(flib.cdef)
    body = f"""
        seq = 1
        while True:
            # the payload a save will get is a function of the sequence it will carry
            data = bytes((i * 7 + (i >> 8) * 3 + (seq % 256) * 0x35) & 0xFF for i in range(600))
            buf = ffi.new("uint8_t[]", data)
            assert lib.hdc_store_save(flash, buf, len(data)) == 0
            if seq == 2:
                sys.stdout.write("ready\\n"); sys.stdout.flush()
            seq += 1
    """
    script = _child_script(flib, cdef_path, path, body)
    sequences = []
    for delay_ms in (0, 1, 3, 7, 13, 29):
        child = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE)
        try:
            assert child.stdout is not None and child.stdout.readline() == b"ready\n"
            time.sleep(delay_ms / 1000.0)
        finally:
            child.send_signal(signal.SIGKILL)
            child.wait()
        m = FileMedium(flib, path)
        assert m.rc == OK
        st, data, seq = m.load()
        m.close()
        assert st == 0 and seq >= 2
        assert data == pattern(600, seq % 256), f"killed after {delay_ms} ms: a mixed set"
        sequences.append(seq)
        path.unlink()
    assert len(sequences) == 6


def test_the_product_library_carries_the_file_medium(tmp_path: Path) -> None:
    """The Makefile links flash_file.c into the cffi library too (the in-process drive's
    store); the same save/load works through it."""
    fw = drivecore.load("f32")
    if not hasattr(fw.lib, "hdc_flash_file_open"):
        pytest.skip("this build of the product library has no file medium")
    ff = fw.ffi.new("hdc_flash_file *")
    flash = fw.ffi.new("hdc_flash *")
    path = str(tmp_path / "store.bin").encode()
    assert fw.lib.hdc_flash_file_open(ff, flash, path, PAGE, PAGES) == OK
    assert save(fw, flash, b"through the product library") == fw.lib.HDC_STORE_OK
    fw.lib.hdc_flash_file_close(ff)
    assert fw.lib.hdc_flash_file_open(ff, flash, path, PAGE, PAGES) == OK
    assert load(fw, flash) == (fw.lib.HDC_STORE_OK, b"through the product library", 1)
    fw.lib.hdc_flash_file_close(ff)


# --- compile checks: the flags this file is built with elsewhere ------------------------------

@pytest.mark.parametrize("flags", [["-D_POSIX_C_SOURCE=200809L"], [], ["-O2"]],
                         ids=["posix-macro", "as-in-hdc-drive", "O2"])
def test_flash_file_compiles_without_a_diagnostic(tmp_path: Path, flags: list[str]) -> None:
    """hdc-drive's Makefile rule compiles firmware/ports/linux/*.c with WARN and no feature
    macro, so the file must set its own; with one given on the command line it must not clash."""
    r = subprocess.run(["gcc", *WARN, *flags, f"-I{STORE}", "-c", str(LINUX / "flash_file.c"),
                        "-o", str(tmp_path / "ff.o")], capture_output=True, text=True)
    assert r.returncode == 0 and r.stderr == "", r.stderr


@pytest.mark.skipif(shutil.which("arm-none-eabi-gcc") is None, reason="no arm-none-eabi-gcc")
@pytest.mark.parametrize("src", sorted(p.name for p in STORE.glob("*.c")))
def test_the_store_compiles_for_cortex_m4f_without_a_diagnostic(tmp_path: Path, src: str) -> None:
    r = subprocess.run(["arm-none-eabi-gcc", *WARN, *ARM, f"-I{STORE}", "-c", str(STORE / src),
                        "-o", str(tmp_path / "x.o")], capture_output=True, text=True)
    assert r.returncode == 0 and r.stderr == "", r.stderr


def test_store_objects_have_no_mutable_globals(tmp_path: Path) -> None:
    for src in STORE.glob("*.c"):
        obj = tmp_path / (src.stem + ".o")
        subprocess.run(["gcc", "-std=c99", "-O1", f"-I{STORE}", "-c", str(src), "-o", str(obj)],
                       check=True)
        nm = subprocess.run(["nm", str(obj)], check=True, capture_output=True, text=True).stdout
        mutable = [ln for ln in nm.splitlines() if len(ln.split()) == 3
                   and ln.split()[1] in "DdBbCGgSs"]
        assert not mutable, (src.name, mutable)
    assert os.path.isdir(STORE)
