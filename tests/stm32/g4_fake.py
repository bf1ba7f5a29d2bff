"""Builds the STM32G474 drivers natively against the register-level fakes (fake_g4.c) and
wraps the harness calls in typed Python."""
from __future__ import annotations

import re
import subprocess
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cffi

REPO = Path(__file__).resolve().parents[2]
PORT = REPO / "firmware" / "ports" / "stm32g474"
HERE = Path(__file__).resolve().parent
WARN = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-Wshadow", "-Wstrict-prototypes",
        "-Wmissing-prototypes", "-Wvla", "-Wcast-qual", "-Wdouble-promotion", "-Wundef"]
INCLUDES = [f"-I{REPO / 'firmware' / d}" for d in (
    "core/include", "protocol", "protocol/generated", "drive", "drive/generated", "store",
    "boot", "ports/stm32g474")]

# Driver status codes (fdcan.h, flash.h)
CAN_OK, CAN_E_ARG, CAN_E_TIMEOUT, CAN_E_FULL, CAN_E_BUS_OFF, CAN_E_VERIFY = 0, -1, -2, -3, -4, -5
FLASH_OK, FLASH_E_RANGE, FLASH_E_ALIGN, FLASH_E_NOT_ERASED, FLASH_E_IO, FLASH_E_ECC = (
    0, -1, -2, -3, -4, -5)

# FDCAN register offsets, RM0440 44.4 register map (written independently of g4_regs.h)
CCCR, NBTP, ECR, PSR, IR, IE, ILS, ILE, RXGFC, RXF0S, TXBC, TXFQS = (
    0x18, 0x1C, 0x40, 0x44, 0x50, 0x54, 0x58, 0x5C, 0x80, 0x90, 0xC0, 0xC4)
TXBAR, TXBCR = 0xCC, 0xD0
# FLASH register offsets, RM0440 3.7
F_ACR, F_SR, F_CR, F_ECCR = 0x00, 0x10, 0x14, 0x18
# WWDG register offsets, RM0440 43.5
W_CR, W_CFR, W_SR = 0x00, 0x04, 0x08
PCLK1_MHZ = 170
# fake_wwdg_last_cause
CAUSE_NONE, CAUSE_EARLY, CAUSE_LATE, CAUSE_SOFTWARE = 0, 1, 2, 3
# hdc_g4_checkpoint (wwdg.h) and hdc_g4_feed_result
CP_NONE, CP_MEASURE, CP_JOINT_TICK, CP_TASK_TICK, CP_TRANSMIT, CP_TIMEOUT, CP_FEED, CP_BEGIN = range(8)
FEED_REFRESHED, FEED_DEFERRED, FEED_TRIPPED = 0, 1, 2


def cdef_text(header: Path) -> str:
    """The harness header without its preprocessor lines: cffi parses the declarations."""
    return "\n".join(line for line in header.read_text().splitlines()
                     if not line.lstrip().startswith("#"))


def build_shared(out: Path, sources: list[Path], extra: list[str] | None = None,
                 objects: list[Path] | None = None) -> Path:
    cmd = ["gcc", *WARN, "-O1", "-fPIC", "-shared", "-DHDC_G4_FAKE_BUS=1", *INCLUDES,
           f"-I{HERE}", *(extra or []), *map(str, sources), *map(str, objects or []),
           "-o", str(out), "-lm"]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    assert proc.returncode == 0, f"{' '.join(cmd)}\n{proc.stderr}"
    assert proc.stderr == "", proc.stderr   # warning-free
    return out


# The vendored libsodium subset and the flags it builds warning-free with (firmware/boot/
# boot.mk's SODIUM_CFLAGS: it does not under WARN's -Wshadow/-Wcast-qual).
SODIUM = REPO / "third_party" / "libsodium"
SODIUM_SRCS = [SODIUM / p for p in (
    "crypto_sign/ed25519/ref10/open.c", "crypto_sign/ed25519/ref10/sign.c",
    "crypto_core/ed25519/ref10/ed25519_ref10.c", "crypto_hash/sha512/cp/hash_sha512_cp.c",
    "crypto_hash/sha256/cp/hash_sha256_cp.c", "crypto_verify/verify.c")]
SODIUM_FLAGS = ["-std=c99", "-pedantic", "-Wall", "-Wextra", "-Werror", "-Wno-unused-function",
                "-Wvla", "-Wundef", "-Wstrict-prototypes", "-DCONFIGURED=1",
                f"-I{SODIUM / 'include' / 'sodium'}"]
BOOT_CORE = sorted((REPO / "firmware" / "boot").glob("*.c")) + [
    REPO / "firmware" / "boot" / "generated" / "boot_keys.c"]


def build_sodium(out_dir: Path) -> list[Path]:
    """libsodium's objects, position-independent, for a shared library of the tests."""
    objects = []
    for src in SODIUM_SRCS:
        obj = out_dir / (src.stem + ".o")
        cmd = ["gcc", *SODIUM_FLAGS, "-O1", "-fPIC", "-c", str(src), "-o", str(obj)]
        proc = subprocess.run(cmd, capture_output=True, text=True)
        assert proc.returncode == 0 and proc.stderr == "", f"{' '.join(cmd)}\n{proc.stderr}"
        objects.append(obj)
    return objects


@dataclass
class Frame:
    id: int
    dlc: int
    data: bytes


class G4Fake:
    """The fakes and the drivers in one shared library."""

    def __init__(self, lib_path: Path, extra_cdef: str = "") -> None:
        self.ffi = cffi.FFI()
        self.ffi.cdef(cdef_text(HERE / "fake_g4.h") + extra_cdef)
        self.lib: Any = self.ffi.dlopen(str(lib_path))

    # ---- FDCAN ----
    def can_reset(self) -> None:
        self.lib.fake_can_reset()

    def can_init(self, ids: list[int], kernel_hz: int = 170_000_000, bitrate: int = 1_000_000,
                 disable_retransmission: bool = False) -> int:
        arr = self.ffi.new("uint16_t[]", ids or [0])
        return int(self.lib.h_can_init(arr, len(ids), kernel_hz, bitrate, int(disable_retransmission)))

    def timing(self, kernel_hz: int, bitrate: int, sp: int) -> tuple[int, tuple[int, int, int, int]]:
        p = [self.ffi.new("uint32_t *") for _ in range(4)]
        st = int(self.lib.h_can_timing(kernel_hz, bitrate, sp, *p))
        return st, (p[0][0], p[1][0], p[2][0], p[3][0])

    def reg(self, offset: int) -> int:
        return int(self.lib.fake_can_peek(offset))

    def ram(self, word: int) -> int:
        return int(self.lib.fake_can_ram(word))

    def push(self, can_id: int, data: bytes = b"", xtd: bool = False, rtr: bool = False,
             dlc: int | None = None) -> int:
        buf = self.ffi.new("uint8_t[8]", list(data[:8]) + [0] * (8 - len(data[:8])))
        return int(self.lib.fake_can_rx_push(can_id, int(xtd), int(rtr),
                                             len(data) if dlc is None else dlc, buf))

    def pop_tx(self) -> tuple[int, int, int, int] | None:
        w = [self.ffi.new("uint32_t *") for _ in range(4)]
        if not self.lib.fake_can_tx_pop(*w):
            return None
        return (w[0][0], w[1][0], w[2][0], w[3][0])

    def receive(self) -> Frame | None:
        can_id = self.ffi.new("uint32_t *")
        dlc = self.ffi.new("uint8_t *")
        data = self.ffi.new("uint8_t[8]")
        if not self.lib.h_can_receive(can_id, dlc, data):
            return None
        return Frame(can_id[0], dlc[0], bytes(data[0:8]))

    def receive_all(self) -> list[Frame]:
        out = []
        while (f := self.receive()) is not None:
            out.append(f)
        return out

    def send(self, can_id: int, data: bytes, dlc: int | None = None) -> int:
        buf = self.ffi.new("uint8_t[8]", list(data[:8]) + [0] * (8 - len(data[:8])))
        return int(self.lib.h_can_send(can_id, len(data) if dlc is None else dlc, buf))

    def stat(self, name: str) -> int:
        v = int(self.lib.h_can_stat(name.encode()))
        assert v != 0xDEADBEEF, name
        return v

    def fake_stat(self, name: str) -> int:
        v = int(self.lib.fake_can_stat(name.encode()))
        assert v != 0xDEADBEEF, name
        return v

    def write_log(self) -> list[tuple[int, int]]:
        return [(int(self.lib.fake_can_log_offset(i)), int(self.lib.fake_can_log_value(i)))
                for i in range(self.lib.fake_can_log_len())]

    # ---- flash ----
    def flash_reset(self, dual_bank: bool = True) -> None:
        self.lib.fake_flash_reset(int(dual_bank))

    def flash_open(self, offset: int = 0x7E000, size: int = 0x2000,
                   polls: int = 100_000) -> tuple[int, int, int, int]:
        p = [self.ffi.new("uint32_t *") for _ in range(3)]
        st = int(self.lib.h_flash_open(offset, size, polls, *p))
        return st, p[0][0], p[1][0], p[2][0]

    def flash_bytes(self, offset: int, length: int) -> bytes:
        return bytes(self.lib.fake_flash_byte(offset + i) for i in range(length))

    def flash_read(self, offset: int, length: int) -> tuple[int, bytes]:
        buf = self.ffi.new("uint8_t[]", max(length, 1))
        st = int(self.lib.h_flash_read(offset, buf, length))
        return st, bytes(buf[0:length])

    def flash_program(self, offset: int, data: bytes) -> int:
        buf = self.ffi.new("uint8_t[]", list(data) or [0])
        return int(self.lib.h_flash_program(offset, buf, len(data)))

    def flash_erase(self, page: int) -> int:
        return int(self.lib.h_flash_erase(page))

    def flash_stat(self, name: str) -> int:
        v = int(self.lib.fake_flash_stat(name.encode()))
        assert v != 0xDEADBEEF, name
        return v

    # the whole array (offsets from 0x08000000)
    def array_write(self, offset: int, data: bytes) -> None:
        buf = self.ffi.new("uint8_t[]", list(data) or [0])
        self.lib.fake_flash_write(offset, buf, len(data))

    def array_read(self, offset: int, length: int) -> bytes:
        buf = self.ffi.new("uint8_t[]", max(length, 1))
        self.lib.fake_flash_read(offset, buf, length)
        return bytes(buf[0:length])

    def flash_log(self) -> list[tuple[int, int, int]]:
        """(kind 1 erase / 2 program, offset, CR of an erase) of every operation done."""
        lib = self.lib
        return [(int(lib.fake_flash_log_kind(i)), int(lib.fake_flash_log_offset(i)),
                 int(lib.fake_flash_log_cr(i))) for i in range(lib.fake_flash_log_len())]


@dataclass
class WwdgConfig:
    wdgtb: int
    t: int
    w: int
    step_ns: int
    early_ns: int
    open_ns: int
    close_ns: int
    late_ns: int


class Wwdg:
    """The WWDG fake, the clock that drives it, and the driver and monitor through it."""

    def __init__(self, fake: G4Fake) -> None:
        self.ffi, self.lib = fake.ffi, fake.lib

    def reset(self, phase: int = 0) -> None:
        self.lib.fake_wwdg_reset(phase)

    def advance_us(self, us: float) -> None:
        self.lib.fake_clock_advance(round(us * PCLK1_MHZ))

    @property
    def now_us(self) -> float:
        return int(self.lib.fake_clock_now()) / PCLK1_MHZ

    @property
    def resets(self) -> int:
        return int(self.lib.fake_wwdg_resets())

    @property
    def cause(self) -> int:
        return int(self.lib.fake_wwdg_last_cause())

    @property
    def counter(self) -> int:
        return int(self.lib.fake_wwdg_counter())

    def reg(self, offset: int) -> int:
        return int(self.lib.fake_wwdg_peek(offset))

    def stat(self, name: str) -> int:
        v = int(self.lib.fake_wwdg_stat(name.encode()))
        assert v != 0xDEADBEEF, name
        return v

    def log(self) -> list[tuple[int, int]]:
        return [(int(self.lib.fake_wwdg_log_offset(i)), int(self.lib.fake_wwdg_log_value(i)))
                for i in range(self.lib.fake_wwdg_log_len())]

    def config(self, period_us: int, pclk_hz: int = 170_000_000) -> WwdgConfig | None:
        out = self.ffi.new("uint32_t[8]")
        if not self.lib.h_wd_config(pclk_hz, period_us, out):
            return None
        return WwdgConfig(*[int(v) for v in out])

    # the driver and the sequence monitor
    def start(self, period_us: int = 1000, primed: bool = False) -> None:
        assert self.lib.h_wd_start(period_us, int(primed)) == 0

    def passes(self, *checkpoints: int) -> None:
        for cp in checkpoints:
            self.lib.h_wd_pass(cp)

    def joint_tick(self, task_cycle: bool = False) -> None:
        self.lib.h_wd_joint_tick(int(task_cycle))

    def feed(self) -> int:
        return int(self.lib.h_wd_feed())

    def mon(self, name: str) -> int:
        v = int(self.lib.h_wd_stat(name.encode()))
        assert v != 0xDEADBEEF, name
        return v


def drive_rx_ids() -> set[int]:
    """The IDs hdc_drive_receive handles: the case labels of its switch (drive.c) resolved
    through the frame id enum (hdc_can_e2e.h)."""
    enum = dict(re.findall(r"(HDC_CAN_ID_\w+)\s*=\s*(0x[0-9A-Fa-f]+)",
                           (REPO / "firmware/protocol/generated/hdc_can_e2e.h").read_text()))
    src = (REPO / "firmware/drive/drive.c").read_text()
    body = src[src.index("void hdc_drive_receive("):]
    body = body[:body.index("\n}\n")]
    labels = re.findall(r"case (HDC_CAN_ID_\w+):", body)
    assert labels, "no case labels found in hdc_drive_receive"
    return {int(enum[label], 16) for label in labels}
