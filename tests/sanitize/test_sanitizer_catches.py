"""The sanitizer build (tests/sanitize/sanitize.mk) finds what it is there to find, and the
firmware it runs is the sanitized one.

A copy of firmware/protocol/e2e_p02.c with a planted out-of-bounds write, and one with a
planted signed overflow, built with the make rule's flags and called through the public API,
abort with the sanitizer's report; the same program on the unchanged file runs clean. So does a
generated encoder given a value its integer cannot hold (the float-cast-overflow check). Under
`make test-sanitize` (HDC_NATIVE_DIR pointing at the sanitizer build) the library the tests
load is checked to be that build, and the sanitized hdc-drive runs its start-up paths clean."""
from __future__ import annotations

import os
import re
import shutil
import subprocess
from pathlib import Path

import pytest

import drivecore

REPO = Path(__file__).resolve().parents[2]
MAKE_RULES = Path(__file__).with_name("sanitize.mk")
E2E_SOURCE = REPO / "firmware" / "protocol" / "e2e_p02.c"
CODEC_SOURCE = REPO / "firmware" / "protocol" / "generated" / "hdc_can.c"
SANITIZER_REPORT = re.compile(r"ERROR: (AddressSanitizer|LeakSanitizer)|runtime error:")


def make_flags() -> list[str]:
    """SAN_FLAGS of sanitize.mk: the planted bugs build with exactly what the library does."""
    line = re.search(r"^SAN_FLAGS\s*:=\s*(.+)$", MAKE_RULES.read_text(), re.MULTILINE)
    assert line, f"{MAKE_RULES} has no SAN_FLAGS line"
    return line.group(1).split()


def _tool_env() -> dict[str, str]:
    # gcc and the planted program run without the preloaded runtime of the pytest process
    return {k: v for k, v in os.environ.items() if k != "LD_PRELOAD"}


def _asan_available() -> bool:
    path = subprocess.run(["gcc", "-print-file-name=libasan.so"], capture_output=True,
                          text=True).stdout.strip()
    return os.path.isabs(path) and os.path.exists(path)


needs_asan = pytest.mark.skipif(shutil.which("gcc") is None or not _asan_available(),
                                reason="gcc with libasan (Debian: gcc) is needed")

# A program over the E2E API: a receiver state on the heap (so writing past it is caught), a
# frame with a wrong CRC checked against it.
DRIVER = r"""
#include <stdint.h>
#include <stdlib.h>
#include "e2e_p02.h"

int main(void)
{
    static const hdc_e2e_p02_config_t config = {{0}, 4u, 2u, 0u, 0u, {0u, 0u, 0u, 0u, 0u, 0u, 0u}};
    const uint8_t frame[4] = {0x5Au, 0x01u, 0x02u, 0x03u};
    hdc_e2e_p02_rx_state_t *state = malloc(sizeof *state);
    unsigned i;
    if (state == NULL || hdc_e2e_p02_rx_init(state) != HDC_E2E_OK) {
        return 3;
    }
    /* counters near INT32_MAX: an addition done in int would overflow */
    state->error_count = 0x7FFFFFFFu;
    for (i = 0u; i < (unsigned)HDC_E2E_STATUS_COUNT; ++i) {
        state->status_count[i] = 0x7FFFFFFFu;
    }
    (void)hdc_e2e_p02_check(&config, state, frame, sizeof frame);
    free(state);
    return 0;
}
"""

OUT_OF_BOUNDS = ("for (i = 0u; i < (size_t)HDC_E2E_STATUS_COUNT; ++i) {\n"
                 "        state->status_count[i] = 0u;",
                 "for (i = 0u; i <= (size_t)HDC_E2E_STATUS_COUNT; ++i) { /* planted */\n"
                 "        state->status_count[i] = 0u;")
SIGNED_OVERFLOW = ("return (a > (UINT32_MAX - b)) ? UINT32_MAX : (a + b);",
                   "return (uint32_t)((int32_t)a + (int32_t)b); /* planted */")


# The generated torque encoder, given what its caller passes on the command line.
CODEC_DRIVER = r"""
#include <stdio.h>
#include <stdlib.h>
#include "hdc_can.h"

int main(int argc, char **argv)
{
    const float tau = argc > 1 ? strtof(argv[1], NULL) : 0.0f;
    printf("%d\n", (int)hdc_can_torque_cmd_tau1_encode(tau));
    return 0;
}
"""


def _build_and_run(tmp: Path, plant: tuple[str, str] | None, source: Path = E2E_SOURCE,
                   driver: str = DRIVER, args: tuple[str, ...] = ()
                   ) -> subprocess.CompletedProcess[str]:
    text = source.read_text()
    if plant is not None:
        old, new = plant
        assert text.count(old) == 1, (f"{source.name} no longer holds the line the planted "
                                      f"bug replaces: update it ({old!r})")
        text = text.replace(old, new)
    (tmp / source.name).write_text(text)
    (tmp / "driver.c").write_text(driver)
    exe = tmp / "planted"
    subprocess.run(["gcc", "-std=c99", *make_flags(), f"-I{E2E_SOURCE.parent}",
                    f"-I{CODEC_SOURCE.parent}", str(tmp / source.name), str(tmp / "driver.c"),
                    "-o", str(exe), "-lm"],
                   check=True, capture_output=True, text=True, env=_tool_env())
    return subprocess.run([str(exe), *args], capture_output=True, text=True, timeout=60,
                          env={**_tool_env(), "ASAN_OPTIONS": "detect_leaks=0",
                               "UBSAN_OPTIONS": "print_stacktrace=1:halt_on_error=1"})


def test_the_make_rule_has_the_issue_s_flags() -> None:
    flags = make_flags()
    sanitizers = next(f for f in flags if f.startswith("-fsanitize="))
    assert {"address", "undefined"} <= set(sanitizers.removeprefix("-fsanitize=").split(","))
    for flag in ("-fno-sanitize-recover=all", "-fno-omit-frame-pointer", "-g", "-O1"):
        assert flag in flags


@needs_asan
def test_the_unchanged_file_runs_clean(tmp_path: Path) -> None:
    r = _build_and_run(tmp_path, None)
    assert r.returncode == 0, r.stderr
    assert not SANITIZER_REPORT.search(r.stderr), r.stderr


@needs_asan
def test_a_planted_out_of_bounds_write_aborts(tmp_path: Path) -> None:
    r = _build_and_run(tmp_path, OUT_OF_BOUNDS)
    assert r.returncode != 0
    assert "AddressSanitizer: heap-buffer-overflow" in r.stderr, r.stderr
    assert "hdc_e2e_p02_rx_init" in r.stderr   # -g: the report names the function


@needs_asan
def test_a_planted_signed_overflow_aborts(tmp_path: Path) -> None:
    r = _build_and_run(tmp_path, SIGNED_OVERFLOW)
    assert r.returncode != 0
    assert "runtime error: signed integer overflow" in r.stderr, r.stderr


@needs_asan
def test_a_float_to_int_conversion_out_of_range_aborts(tmp_path: Path) -> None:
    """torque_raw clamps before it encodes; a caller that did not would be undefined here."""
    clean = _build_and_run(tmp_path, None, CODEC_SOURCE, CODEC_DRIVER, ("100.0",))
    assert clean.returncode == 0 and clean.stdout.strip() == "5000", clean.stderr
    r = _build_and_run(tmp_path, None, CODEC_SOURCE, CODEC_DRIVER, ("1e6",))
    assert r.returncode != 0
    assert "is outside the range of representable values" in r.stderr, r.stderr


# -- under make test-sanitize ----------------------------------------------------------------

def _sanitized_build() -> Path | None:
    """The library directory, when it is a sanitizer build (its library links libasan)."""
    so = drivecore.build_dir() / "libhdc_f32.so"
    return drivecore.build_dir() if so.exists() and b"__asan_report" in so.read_bytes() else None


under_sanitize = pytest.mark.skipif(_sanitized_build() is None,
                                    reason="not a sanitizer build: make test-sanitize runs this")


@under_sanitize
def test_the_tests_load_the_sanitized_library() -> None:
    for precision in ("f32", "f64"):
        fw = drivecore.load(precision)
        assert fw.lib.hdc_e2e_status_usable(fw.lib.HDC_E2E_OK)
        so = (drivecore.build_dir() / f"libhdc_{precision}.so").read_bytes()
        assert b"__ubsan_handle" in so   # UBSan too, not only ASan
    maps = Path("/proc/self/maps").read_text()
    assert str(drivecore.build_dir().resolve() / "libhdc_f32.so") in maps
    assert "libasan" in maps


@under_sanitize
def test_the_sanitized_hdc_drive_starts_and_stops_clean(tmp_path: Path) -> None:
    """hdc-drive's start-up paths (arguments, configuration file, the file-backed store and
    the boot from it) until the bus: there is no SocketCAN here, so it stops at opening the
    interface, the sanitizers watching all the way."""
    drive = drivecore.build_dir() / "hdc-drive"
    assert b"__asan_report" in drive.read_bytes()
    from hil.bench.firmware_config import RunVariant, firmware_config, write_config_file
    from hil.scenario import load_scenario
    fw = drivecore.load("f32")
    config = write_config_file(fw, firmware_config(fw, load_scenario(), RunVariant("deadbeat")),
                               tmp_path / "drive.cfg")
    bad_config = tmp_path / "bad.cfg"
    bad_config.write_bytes(config.read_bytes()[:-7] + b"garbage")
    runs = {
        "help": (["--help"], 0),
        "bad argument": (["--mode", "sideways"], 2),
        "configuration": (["--config", str(config), "--interface", "hdcnone0"], 2),
        "bad configuration": (["--config", str(bad_config), "--interface", "hdcnone0"], 2),
        "new store": (["--store", str(tmp_path / "flash.bin"), "--interface", "hdcnone0"], 2),
        "store again": (["--store", str(tmp_path / "flash.bin"), "--interface", "hdcnone0"], 2),
    }
    # a program of its own (not CPython's allocations): leaks are findings here
    env = {**_tool_env(), "ASAN_OPTIONS": "detect_leaks=1",
           "UBSAN_OPTIONS": "print_stacktrace=1:halt_on_error=1"}
    for what, (args, code) in runs.items():
        r = subprocess.run([str(drive), *args], capture_output=True, text=True, timeout=60,
                           env=env)
        assert not SANITIZER_REPORT.search(r.stderr), f"{what}:\n{r.stderr}"
        assert r.returncode == code, f"{what}: exit {r.returncode}\n{r.stderr}"
