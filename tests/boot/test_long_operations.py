"""Long operations in steps (issue 16): the erase routine (FF00), RequestTransferExit's read-back
hash and the check routine (FF01) run one flash page or one hash chunk per server poll
(boot_update.h, "Long operations in steps"), answered 0x78 at once and again before P2*
expires, on the server's millisecond tick.

The medium here is slow on the pump's simulated clock: each page erase (and, where a test says
so, each read) moves the clock on inside the poll that does it, as a 22-40 ms STM32G474 page
erase does. Nothing depends on the machine's speed: every time asserted is simulated."""
from __future__ import annotations

import random
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import can
import pytest

from host.flash import dids

from . import bootcore
from .test_uds_server import (CHECK, NEW, OLD, SLOT_B, Bench, bench, blocks, erase, new_image,
                              payload, read, request_download, send_blocks, unlock)

P2_MS, P2_STAR_MS, S3_MS = 50, 5000, 5000
HASH_STEP = 4096
PAGE = bootcore.PAGE
SLOT_PAGES = bootcore.SLOT_BYTES // PAGE             # 104
REQ, RESP, FUNC = 0x7E0, 0x7E8, 0x7DF


class SlowArray(bootcore.RamArray):
    """The RAM flash behind ops of its own: every page erase (and read, if read_ms) advances
    `clock` (the pump) by erase_ms inside the poll that does it; every op is logged."""

    def __init__(self, boot: bootcore.BootLib) -> None:
        super().__init__(boot)
        self.ram = self.flash                          # the RAM medium's own hdc_flash
        ops = self.ram.ops
        self._read = self.ffi.callback("int(void *, uint32_t, uint8_t *, uint32_t)", self._on_read)
        self._erase = self.ffi.callback("int(void *, uint32_t)", self._on_erase)
        self._program = self.ffi.callback("int(void *, uint32_t, const uint8_t *, uint32_t)",
                                          self._on_program)
        self._orig = (ops.read, ops.erase_page, ops.program)
        self.slow_ops = self.ffi.new("hdc_flash_ops *", {"read": self._read, "erase_page": self._erase,
                                                          "program": self._program})
        self.flash = self.ffi.new("hdc_flash *", {"ops": self.slow_ops, "ctx": self.ram.ctx,
                                                  "page_size": self.ram.page_size,
                                                  "page_count": self.ram.page_count,
                                                  "write_unit": self.ram.write_unit})
        self.clock: Any = None
        self.erase_ms = 0
        self.read_ms = 0
        self.log: list[tuple[str, int, int]] = []      # (op, offset or page, length)
        self.on_erase: Callable[[int], None] | None = None

    def _tick(self, ms: int) -> None:
        if self.clock is not None and ms:
            self.clock.now += ms

    def _on_read(self, ctx: Any, off: int, dst: Any, n: int) -> int:
        self.log.append(("read", off, n))
        self._tick(self.read_ms)
        return self._orig[0](ctx, off, dst, n)

    def _on_erase(self, ctx: Any, page: int) -> int:
        self.log.append(("erase", page, PAGE))
        self._tick(self.erase_ms)
        if self.on_erase is not None:
            self.on_erase(sum(1 for op in self.log if op[0] == "erase"))
        return self._orig[1](ctx, page)

    def _on_program(self, ctx: Any, off: int, src: Any, n: int) -> int:
        self.log.append(("program", off, n))
        return self._orig[2](ctx, off, src, n)


@pytest.fixture(scope="module")
def factory_flash(boot: bootcore.BootLib, keyset: bootcore.KeySet) -> tuple[bytes, bytes]:
    m = bootcore.RamArray(boot)
    bootcore.factory(boot, m, keyset, payload(1), version=OLD)
    return m.snapshot()


@pytest.fixture
def slow(boot: bootcore.BootLib, factory_flash: tuple[bytes, bytes]) -> SlowArray:
    m = SlowArray(boot)
    m.restore(factory_flash)
    return m


# ---- the bus log as requests and their answers ----

@dataclass
class Exchange:
    sid: int
    done_ms: int                                        # the request's last frame
    answers: list[tuple[int, bytes]] = field(default_factory=list)   # (ms, first UDS bytes)

    @property
    def pending(self) -> list[int]:
        return [ms for ms, a in self.answers if a[:1] == b"\x7f" and a[2:3] == b"\x78"]

    @property
    def final(self) -> bytes:
        return self.answers[-1][1]

    def gaps(self) -> list[int]:
        times = [self.done_ms] + [ms for ms, _ in self.answers]
        return [b - a for a, b in zip(times, times[1:])]


def exchanges(bench_: Bench) -> list[Exchange]:
    """Physical and functional requests from the log, each with the drive's answers to it:
    an answer (ISO-TP SF/FF first bytes; flow control and CFs left out) belongs to the latest
    request of its service (positive SID - 0x40, or 0x7F's second byte)."""
    out: list[Exchange] = []
    remaining = 0
    with bench_.pump.lock:
        log = list(bench_.pump.log)
    for f in log:
        pci = f.data[0] >> 4
        if not f.from_drive and f.id in (REQ, FUNC):
            if pci == 0:
                out.append(Exchange(f.data[1], f.ms))
            elif pci == 1:
                remaining = ((f.data[0] & 0xF) << 8 | f.data[1]) - 6
                out.append(Exchange(f.data[2], -1))
            elif pci == 2 and out and out[-1].done_ms < 0:
                remaining -= 7
                if remaining <= 0:
                    out[-1].done_ms = f.ms
        elif f.from_drive and pci in (0, 1):
            body = f.data[1:1 + (f.data[0] & 0xF)] if pci == 0 else f.data[2:8]
            sid = body[1] if body[0] == 0x7F else body[0] - 0x40
            mine = [x for x in out if x.sid == sid]
            assert mine, f"an answer to no request: {body.hex()}"
            mine[-1].answers.append((f.ms, body))
    return out


def only(xs: list[Exchange], sid: int, nth: int = 0) -> Exchange:
    found = [x for x in xs if x.sid == sid]
    return found[nth]


def erases_per_poll(b: Bench, medium: SlowArray) -> list[int]:
    """Wrap the drive's poll: how many page erases each poll did."""
    counts: list[int] = []
    inner = b.drive.poll

    def poll(now: int) -> None:
        before = sum(1 for op in medium.log if op[0] == "erase")
        inner(now)
        counts.append(sum(1 for op in medium.log if op[0] == "erase") - before)

    with b.pump.lock:
        b.pump._poll = poll
    return counts


def read_bytes_per_poll(b: Bench, medium: SlowArray) -> list[int]:
    counts: list[int] = []
    inner = b.pump._poll

    def poll(now: int) -> None:
        before = len(medium.log)
        inner(now)
        counts.append(sum(n for op, _, n in medium.log[before:] if op == "read"))

    with b.pump.lock:
        b.pump._poll = poll
    return counts


# ============ through the UDS server, on a slow medium ============

def test_a_slow_whole_slot_erase_answers_0x78_within_p2_and_again_before_p2_star(boot, slow, keyset) -> None:
    """104 pages at 40 ms (4.16 s of erase): 0x78 at once, again every P2*/2, never a gap of
    P2* (or even P2*/2 + one page) between the answers, then the positive answer."""
    with bench(boot, slow, keyset) as b:
        unlock(b)
        per_poll = erases_per_poll(b, slow)
        slow.clock, slow.erase_ms = b.pump, 40
        slow.log.clear()
        b.pump.clear_log()
        answer = erase(b, SLOT_B, bootcore.SLOT_BYTES)
        assert answer.service_data.routine_id_echo == 0xFF00
        x = only(exchanges(b), 0x31)
    pages = [page for op, page, _ in slow.log if op == "erase"]
    b_first = (SLOT_B - bootcore.FLASH_BASE) // PAGE
    assert pages == list(range(b_first, b_first + SLOT_PAGES))      # header page first, once each
    assert max(per_poll) == 1                                         # one page per poll
    assert x.final == bytes([0x71, 0x01, 0xFF, 0x00])
    assert all(a[:3] == b"\x7f\x31\x78" for _, a in x.answers[:-1])
    assert x.answers[0][0] - x.done_ms < P2_MS                        # the first 0x78 within P2
    assert len(x.pending) >= 2                                        # 4.16 s: re-sent at least once
    assert max(x.gaps()) <= P2_STAR_MS // 2 + 40 < P2_STAR_MS
    assert x.answers[-1][0] - x.done_ms >= SLOT_PAGES * 40            # the answer came after the work


def test_a_slow_update_keeps_every_answer_within_p2_star(boot, slow, keyset) -> None:
    """Erase, download, RequestTransferExit and check on a medium that takes 40 ms per page
    erase and 75 ms per 256-byte read (a 4 KiB hash step: 1.2 s): every long request is
    answered 0x78 within P2, then no gap reaches P2*, and the image is installed."""
    img = new_image(keyset, n=9000)
    with bench(boot, slow, keyset) as b:
        unlock(b)
        reads = read_bytes_per_poll(b, slow)
        slow.clock, slow.erase_ms, slow.read_ms = b.pump, 40, 75
        b.pump.clear_log()
        erase(b, SLOT_B, bootcore.SLOT_BYTES)
        request_download(b, SLOT_B, len(img))
        send_blocks(b, blocks(img))
        b.client.request_transfer_exit()
        status = b.client.start_routine(CHECK).service_data.routine_status_record
        xs = exchanges(b)
        state = read(b, dids.BOOT_STATE)
    assert status == bytes([0])
    assert state.slot("B").installed and state.slot("B").cls == dids.SlotClass.VALID
    assert max(reads) <= HASH_STEP                                     # one hash chunk per poll
    for sid, nth in ((0x31, 0), (0x37, 0), (0x31, 1)):
        x = only(xs, sid, nth)
        assert x.answers[0][1][:3] == bytes([0x7F, sid, 0x78]), x.answers
        assert x.answers[0][0] - x.done_ms < P2_MS
        assert max(x.gaps()) < P2_STAR_MS, (hex(sid), x.gaps())
        assert x.final[0] == sid + 0x40
    rte = only(xs, 0x37)
    assert len(rte.pending) >= 2                # 9,000 B at 75 ms per 256 B: 2.6 s, re-sent
    assert rte.answers[-1][0] - rte.done_ms >= (9000 // 256) * 75
    assert bootcore.Bootloader(boot, slow, keyset).boot == 1


def test_a_pending_erase_outlasts_s3_and_a_tester_present_without_being_aborted(boot, slow, keyset) -> None:
    """An erase of 104 pages at 60 ms (6.24 s, longer than S3 = 5 s). In its middle the tester
    sends a physical TesterPresent (dropped: a request is held) and a functional one (held,
    answered after the erase). The erase completes, the session, the unlock and S3 are kept,
    and the download that follows installs the image."""
    img = new_image(keyset)
    channel_bus = None
    with bench(boot, slow, keyset) as b:
        unlock(b)
        channel_bus = can.Bus(interface="virtual", channel=b.channel)
        try:
            def mid_erase(n: int) -> None:
                if n == 50:
                    channel_bus.send(can.Message(arbitration_id=REQ, data=b"\x02\x3e\x00" + b"\xaa" * 5,
                                                 is_extended_id=False))
                    channel_bus.send(can.Message(arbitration_id=FUNC, data=b"\x02\x3e\x00" + b"\xaa" * 5,
                                                 is_extended_id=False))

            slow.clock, slow.erase_ms, slow.on_erase = b.pump, 60, mid_erase
            b.pump.clear_log()
            erase(b, SLOT_B, bootcore.SLOT_BYTES)
            slow.on_erase = None
            b.pump.wait_until(lambda: any(f.from_drive and f.data[1:3] == b"\x7e\x00" for f in b.pump.log),
                              "the functional TesterPresent's answer")
            xs = exchanges(b)
            assert b.drive.session == 2 and b.drive.server.unlocked
            assert b.drive.server.counters.s3_timeouts == 0 and b.drive.timeouts == 0
            assert b.drive.server.tp.counters.rx_dropped >= 1      # the physical one
            request_download(b, SLOT_B, len(img))                  # still unlocked: no 0x33/0x7F
            send_blocks(b, blocks(img))
            b.client.request_transfer_exit()
        finally:
            channel_bus.shutdown()
    ex = only(xs, 0x31)
    assert ex.final == bytes([0x71, 0x01, 0xFF, 0x00])
    assert ex.answers[-1][0] - ex.done_ms >= SLOT_PAGES * 60 > S3_MS
    assert sum(1 for op, *_ in slow.log if op == "erase") >= SLOT_PAGES
    # the functional TesterPresent is served after the erase's final answer, not in between
    drive_answers = [f.data[1:3] for f in b.pump.log if f.from_drive and f.data[0] >> 4 == 0]
    assert drive_answers.index(b"\x7e\x00") > drive_answers.index(b"\x71\x01")
    assert max(ex.gaps()) < P2_STAR_MS
    core = bootcore.Bootloader(boot, slow, keyset)
    assert core.boot == 1 and core.slots[1].header.version_code != 0
    assert bytes(core.slots[1].header.version[0:len(NEW)]) == NEW.encode()


# ============ the core's step API ============

@pytest.fixture
def ram(boot: bootcore.BootLib, factory_flash: tuple[bytes, bytes]) -> bootcore.RamArray:
    m = bootcore.RamArray(boot)
    m.restore(factory_flash)
    return m


def run_steps(lib: Any, u: Any, started: int) -> tuple[int, int]:
    """Steps until done: (nrc, steps taken)."""
    nrc, steps = started, 0
    while nrc == 0x78:
        nrc = lib.hdc_boot_update_step(u)
        steps += 1
        assert steps < 10_000
    return nrc, steps


@pytest.mark.parametrize("rel,size", [(0, bootcore.SLOT_BYTES), (0, 1), (0, 9512),
                                      (5 * PAGE + 3, 3 * PAGE), (PAGE, PAGE)])
def test_a_stepwise_erase_does_the_blocking_erases_ops_in_the_same_order(boot, keyset, factory_flash,
                                                                         rel, size) -> None:
    logs = []
    for stepwise in (False, True):
        m = SlowArray(boot)
        m.restore(factory_flash)
        bl = bootcore.Bootloader(boot, m, keyset)
        m.log.clear()
        lib, u = boot.lib, bl.update
        if stepwise:
            assert lib.hdc_boot_update_erase_start(u, SLOT_B + rel, size) == 0x78
            assert not m.log                                        # start erases nothing
            assert lib.hdc_boot_update_busy(u) == lib.HDC_BOOT_UPDATE_OP_ERASE
            nrc, steps = run_steps(lib, u, 0x78)
            assert steps == len(m.log)                              # one page per step
        else:
            nrc = lib.hdc_boot_update_erase(u, SLOT_B + rel, size)
        assert nrc == 0 and lib.hdc_boot_update_busy(u) == lib.HDC_BOOT_UPDATE_OP_NONE
        logs.append((list(m.log), u.erased, u.erased_len))
    assert logs[0] == logs[1]
    first = (SLOT_B - bootcore.FLASH_BASE) // PAGE
    assert logs[1][0][0] == ("erase", first, PAGE)                   # the header page first


def test_a_cancelled_erase_leaves_nothing_erased(boot, keyset, ram) -> None:
    lib = boot.lib
    bl = bootcore.Bootloader(boot, ram, keyset)
    img = new_image(keyset)
    u = bl.update
    assert lib.hdc_boot_update_erase(u, SLOT_B, len(img)) == 0
    assert lib.hdc_boot_update_erase_start(u, SLOT_B, bootcore.SLOT_BYTES) == 0x78
    for _ in range(3):
        assert lib.hdc_boot_update_step(u) == 0x78
    # a download now would write into pages the erase never reached
    assert lib.hdc_boot_update_begin(u, SLOT_B, len(img)) == 0x70
    assert lib.hdc_boot_update_busy(u) == lib.HDC_BOOT_UPDATE_OP_NONE
    assert lib.hdc_boot_update_step(u) == 0x24                       # nothing in progress
    assert bootcore.ok(bl.download(img))                              # a full erase again: fine


def test_an_aborted_transfer_exit_installs_nothing(boot, keyset, ram) -> None:
    lib = boot.lib
    bl = bootcore.Bootloader(boot, ram, keyset)
    img = new_image(keyset, n=20000)
    u = bl.update
    assert lib.hdc_boot_update_erase(u, SLOT_B, len(img)) == 0
    assert lib.hdc_boot_update_begin(u, SLOT_B, len(img)) == 0
    for off in range(0, len(img), bootcore.BLOCK):
        assert lib.hdc_boot_update_block(u, img[off:off + bootcore.BLOCK], len(img[off:off + bootcore.BLOCK])) == 0
    assert lib.hdc_boot_update_end_start(u) == 0x78
    assert lib.hdc_boot_update_step(u) == 0x78                       # 4 KiB hashed of 20,000
    lib.hdc_boot_update_abort(u)                                      # S3, a session change
    assert lib.hdc_boot_update_step(u) == 0x24
    assert lib.hdc_boot_update_end(u) == 0x24                        # the download is gone
    core = bootcore.Bootloader(boot, ram, keyset)
    assert core.boot == 0 and not core.slots[1].candidate


def test_a_stepwise_transfer_exit_hashes_a_chunk_per_step(boot, keyset, ram) -> None:
    lib = boot.lib
    bl = bootcore.Bootloader(boot, ram, keyset)
    img = new_image(keyset, n=30001)
    u = bl.update
    assert lib.hdc_boot_update_erase(u, SLOT_B, len(img)) == 0
    assert lib.hdc_boot_update_begin(u, SLOT_B, len(img)) == 0
    for off in range(0, len(img), bootcore.BLOCK):
        part = img[off:off + bootcore.BLOCK]
        assert lib.hdc_boot_update_block(u, part, len(part)) == 0
    assert lib.hdc_boot_update_end_start(u) == 0x78
    nrc, steps = run_steps(lib, u, 0x78)
    assert nrc == 0 and u.state == lib.HDC_BOOT_UPDATE_INSTALLED
    assert steps == -(-30001 // HASH_STEP) + 1                       # the chunks, then the commit
    assert bootcore.Bootloader(boot, ram, keyset).boot == 1


def _reason(lib: Any, info: Any) -> int:
    return 0 if info.candidate else int(info.reason)


def _slot_b_states(boot: bootcore.BootLib, ks: bootcore.KeySet, ram: bootcore.RamArray) -> dict[str, Callable[[], None]]:
    """Ways slot B can be, made on `ram` (slot A confirmed)."""
    base = SLOT_B

    def installed(img: bytes) -> None:
        bl = bootcore.Bootloader(boot, ram, ks)
        assert bootcore.ok(bl.download(img))

    def flip(at: int) -> Callable[[], None]:
        def f() -> None:
            installed(new_image(ks))
            ram.write(base + at, bytes([ram.read(base + at, 1)[0] ^ 0x01]))
        return f

    def erased_mark() -> None:
        installed(new_image(ks))
        ram.write(base + 0x1C0, b"\xff" * 8)           # header and payload valid, never marked

    def torn_mark() -> None:
        installed(new_image(ks))
        ram.write(base + 0x1C7, b"\x00")               # the mark's CRC byte half programmed

    def ecc(at: int) -> Callable[[], None]:
        def f() -> None:
            installed(new_image(ks))
            ram.mark_ecc(base + at)
        return f

    def foreign() -> None:
        img = new_image(ks, hardware_id=0x47340001)
        ram.write(base, img[:0xC0])
        ram.write(base + 0x200, img[0x200:])

    return {
        "empty": lambda: None,
        "candidate": lambda: installed(new_image(ks)),
        "tampered payload": flip(0x200 + 4000),
        "tampered header": flip(0x40),
        "bad signature": flip(0x90),
        "no installed mark": erased_mark,
        "ecc in the payload": ecc(0x200 + 64),
        "ecc in the header": ecc(0x08),
        "foreign board": foreign,
        "damaged magic": flip(0x00),
        "installed mark torn": torn_mark,
    }


@pytest.mark.parametrize("state", ["empty", "candidate", "tampered payload", "tampered header",
                                   "bad signature", "no installed mark", "ecc in the payload",
                                   "ecc in the header", "foreign board", "damaged magic",
                                   "installed mark torn"])
def test_the_stepwise_check_says_what_classify_says(boot, keyset, factory_flash, state) -> None:
    """FF01 in steps reads the target itself: its status must be hdc_boot_classify's verdict
    (candidate 0, else the reason) for every way the target can be."""
    lib, ffi = boot.lib, boot.ffi
    ram = bootcore.RamArray(boot)
    ram.restore(factory_flash)
    _slot_b_states(boot, keyset, ram)[state]()
    info = ffi.new("hdc_boot_slot_info *")
    lib.hdc_boot_classify(ram.flash, keyset.config, 1, info)
    # an update object on B, whatever the decision says now (a trial of B would target A)
    slots = ffi.new("hdc_boot_slot_info[2]")
    lib.hdc_boot_classify(ram.flash, keyset.config, 0, slots + 0)
    lib.hdc_boot_classify(ram.flash, keyset.config, 1, slots + 1)
    d = ffi.new("hdc_boot_decision *", {"target": 1, "protected_slot": 0, "boot": 0})
    u = ffi.new("hdc_boot_update *")
    assert lib.hdc_boot_update_init(u, ram.flash, keyset.config, d, slots)
    status = ffi.new("uint8_t *", 0xEE)
    assert lib.hdc_boot_update_check(u, status) == 0
    assert status[0] == _reason(lib, info), (state, status[0], info.reason, info.candidate)
    assert lib.hdc_boot_update_check_start(u) == 0x78
    nrc, steps = run_steps(lib, u, 0x78)
    assert nrc == 0 and u.op_status == status[0]
    if info.header_parsed and info.reason not in (lib.HDC_BOOT_R_SIGNATURE, lib.HDC_BOOT_R_HARDWARE):
        assert steps >= 2                                    # header, then hash chunks, then mark


def test_random_erase_ranges_match_the_blocking_erase(boot, keyset, factory_flash) -> None:
    """Any range: the same refusal or the same ops, and the same erased extent."""
    rng = random.Random(16)
    lib = boot.lib
    for _ in range(40):
        address = SLOT_B + rng.choice([0, rng.randrange(bootcore.SLOT_BYTES), -PAGE, bootcore.SLOT_BYTES - 1])
        size = rng.choice([0, 1, rng.randrange(1, bootcore.SLOT_BYTES + PAGE), bootcore.SLOT_BYTES])
        results = []
        for stepwise in (False, True):
            m = SlowArray(boot)
            m.restore(factory_flash)
            bl = bootcore.Bootloader(boot, m, keyset)
            m.log.clear()
            if stepwise:
                nrc, _ = run_steps(lib, bl.update, lib.hdc_boot_update_erase_start(bl.update, address, size))
            else:
                nrc = lib.hdc_boot_update_erase(bl.update, address, size)
            results.append((nrc, list(m.log), bl.update.erased, bl.update.erased_len))
        assert results[0] == results[1], (hex(address), size)


# ============ the STM32G474 bootloader's loop (boot_port.c on the register-level fakes) ============

@pytest.fixture(scope="module")
def g4boot(tmp_path_factory: pytest.TempPathFactory) -> Any:
    """tests/stm32's bootloader harness (boot_port.c, the boot core, the fakes), built here."""
    from tests.stm32.g4_boot import Boot
    from tests.stm32.g4_fake import BOOT_CORE, HERE, PORT, SODIUM, G4Fake, build_shared, build_sodium, cdef_text
    tmp = tmp_path_factory.mktemp("g4boot")
    out = tmp / "libg4boot.so"
    build_shared(out, [*BOOT_CORE, bootcore.REPO / "firmware" / "store" / "crc32.c",
                       *(PORT / f for f in ("fdcan.c", "g4_flash.c", "g4_mailbox.c", "g4_rng.c",
                                            "boot_port.c", "wwdg.c")),
                       HERE / "fake_g4.c", HERE / "boot_harness.c"],
                 extra=[f"-I{SODIUM / 'include' / 'sodium'}"], objects=build_sodium(tmp))
    return Boot(G4Fake(out, extra_cdef=cdef_text(HERE / "boot_harness.h")))


class G4Tester:
    """An ISO-TP tester on the fake FDCAN: requests in (at most three frames into the 3-deep
    RX FIFO before the ISR drains it), one bootloader pass at a time, answers out."""

    def __init__(self, bl: Any) -> None:
        self.bl, self.fake = bl, bl.fake
        self.passes: list[tuple[int, int, list[bytes]]] = []   # (erases, feeds, frames) per pass

    def _push(self, frames: list[bytes]) -> None:
        for i in range(0, len(frames), 3):
            for f in frames[i:i + 3]:
                assert self.fake.push(REQ, f) == 0
            self.bl.lib.h_can_isr()

    def run_pass(self) -> list[bytes]:
        erases = sum(1 for kind, *_ in self.bl.log() if kind == 1)
        feeds = int(self.bl.lib.h_boot_watchdog_feeds())
        assert self.bl.pass_() == 0
        out = []
        while (t := self.fake.pop_tx()) is not None:
            out.append(t[2].to_bytes(4, "little") + t[3].to_bytes(4, "little"))
        self.passes.append((sum(1 for kind, *_ in self.bl.log() if kind == 1) - erases,
                            int(self.bl.lib.h_boot_watchdog_feeds()) - feeds, out))
        return out

    def request(self, msg: bytes, limit: int = 5000) -> list[bytes]:
        """Send msg, pass until a final answer; every answer (SF/FF payload starts) in order."""
        if len(msg) <= 7:
            self._push([bytes([len(msg)]) + msg.ljust(7, b"\xaa")])
        else:
            self._push([bytes([0x10 | len(msg) >> 8, len(msg) & 0xFF]) + msg[:6]])
            fc = self.run_pass()
            assert fc and fc[0][0] == 0x30, fc
            cfs = [bytes([0x20 | (n + 1) & 0xF]) + msg[6 + 7 * n:13 + 7 * n].ljust(7, b"\xaa")
                   for n in range((len(msg) - 6 + 6) // 7)]
            self._push(cfs)
        answers: list[bytes] = []
        partial, want = b"", 0
        for _ in range(limit):
            for f in self.run_pass():
                if f[0] >> 4 == 1:                       # a long answer: clear to send
                    want, partial = (f[0] & 0xF) << 8 | f[1], f[2:8]
                    self._push([b"\x30\x00\x00".ljust(8, b"\xaa")])
                elif f[0] >> 4 == 2 and want:
                    partial += f[1:8]
                    if len(partial) >= want:
                        answers.append(partial[:want])
                        want = 0
                elif f[0] >> 4 == 0:
                    answers.append(f[1:1 + (f[0] & 0xF)])
            if answers and answers[-1][:1] + answers[-1][2:3] != b"\x7f\x78":
                return answers
        raise AssertionError(f"no final answer to {msg[:4].hex()} in {limit} passes: {answers}")


def test_the_stm32_loop_erases_a_page_per_pass_and_feeds_the_iwdg_between_them(g4boot) -> None:
    """The STM32 bootloader's pass (hdc_g4_boot_pass, one server poll) runs the whole-slot
    erase one page at a time, the watchdog fed with every page, answering 0x78 first."""
    from host.flash import keys as host_keys
    from host.flash import security
    from tests.stm32.g4_boot import signed
    bl = g4boot
    bl.blank()
    bl.install(0, signed(0))
    bl.lib.h_boot_set_cycle_step(170_000)                      # 1 ms per DWT read
    bl.start(programming=True)
    t = G4Tester(bl)
    while bl.stat("now_ms") < 1100:                            # the 1 s power-on delay of 0x27
        t.run_pass()
    seed_answer = t.request(b"\x27\x01")[-1]
    assert seed_answer[:2] == b"\x67\x01" and len(seed_answer) == 34
    seed = seed_answer[2:]
    service = host_keys.load_private(host_keys.DEV_KEYS / "service.pem")
    assert t.request(b"\x27\x02" + security.unlock_key(service, 1, seed))[-1][:2] == b"\x67\x02"
    t.passes.clear()
    answers = t.request(bytes([0x31, 0x01, 0xFF, 0x00, 0x44]) + SLOT_B.to_bytes(4, "big")
                        + bootcore.SLOT_BYTES.to_bytes(4, "big"))
    assert answers[0] == b"\x7f\x31\x78" and answers[-1] == b"\x71\x01\xff\x00"
    per_pass = [(e, f) for e, f, _ in t.passes]
    assert sum(e for e, _ in per_pass) == SLOT_PAGES
    assert max(e for e, _ in per_pass) == 1                    # one page per pass
    assert all(f >= 1 for e, f in per_pass if e)               # the IWDG fed with every page
    first_78 = next(i for i, (_, _, out) in enumerate(t.passes) if any(f[1:4] == b"\x7f\x31\x78" for f in out))
    first_erase = next(i for i, (e, _, _) in enumerate(t.passes) if e)
    assert first_78 < first_erase                              # the 0x78 left before any erase
