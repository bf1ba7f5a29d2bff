"""Acceptance 2 in-process, exhaustively: a power cut at every flash operation of an update,
torn or not, on the 512 KiB RAM flash in ECC mode (a torn double word reads back as an ECC
double error, as on the STM32G4). The update is driven through boot_update's API, the calls
the UDS server makes (erase, request download, transfer data, request transfer exit).

For every op count n of the update and tear in {no, yes}: restore the flash with a confirmed
image O, cut after n ops, run the update until the drive stops answering, restore power,
power on: the decision boots O or T, T only once the header (H) and the installed mark (I)
are completely in flash; O's slot never saw an erase or program, nothing outside T changed;
and a second update then succeeds and boots. Plus: cuts during the tried and the confirmed
mark, a transfer that stops after any block, and two cuts in a row (the store's double-fault
test is the model)."""
from __future__ import annotations

import os
import random
import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path

import pytest

from host.flash import image

from . import bootcore
from .bootcore import FLASH_BASE, SLOT_BASE, SLOT_BYTES, Bootloader, RamArray, factory, ok, sign

CASES_RUN: dict[str, int] = {}


def changed(payload: bytes, seed: int) -> bytes:
    """Version N+1 of a payload: the same size class, different bytes."""
    rng = random.Random(seed)
    b = bytearray(payload)
    for _ in range(16):
        b[rng.randrange(len(b))] ^= 0xFF
    return bytes(b) + rng.randbytes(rng.randint(1, 40))


def stripped_drive(tmp: Path) -> bytes:
    exe = bootcore.build_dir() / "hdc-drive"
    if not exe.exists():
        pytest.skip("build/native/hdc-drive is missing: run `make native`")
    out = tmp / "hdc-drive.stripped"
    strip = shutil.which("strip")
    if strip is None:
        shutil.copy(exe, out)
    else:
        subprocess.run([strip, "-o", str(out), str(exe)], check=True)
    data = out.read_bytes()
    assert len(data) <= image.PAYLOAD_MAX, "the native drive no longer fits a slot (design R7)"
    return data


def stm32_payload() -> bytes:
    """The STM32 application linked for slot B (engineer D's build), if it is there."""
    d = bootcore.REPO / "build" / "stm32g474"
    for name in ("drive_b.bin", "slot_b.bin"):
        if (d / name).exists():
            return (d / name).read_bytes()
    pytest.skip("no STM32 slot-B binary in build/stm32g474 (make image): the STM32 payload "
                "variant runs once it is built")


@dataclass
class Scenario:
    """A flash with a confirmed O and the image N+1 for the target T."""
    medium: RamArray
    ks: bootcore.KeySet
    start: tuple[bytes, bytes]
    old: int
    target: int
    new_image: bytes
    next_image: bytes
    block: int

    def boot(self) -> Bootloader:
        return Bootloader(bootcore.load(), self.medium, self.ks)

    def outside_target_unchanged(self) -> bool:
        now, was = self.medium.snapshot()[0], self.start[0]
        lo = SLOT_BASE[self.target] - FLASH_BASE
        return now[:lo] == was[:lo] and now[lo + SLOT_BYTES:] == was[lo + SLOT_BYTES:]


def scenario(boot, ks, payload: bytes, *, reverse: bool = False, ecc: bool = True,
             block: int = bootcore.BLOCK) -> Scenario:
    m = RamArray(boot, ecc=ecc)
    factory(boot, m, ks, changed(payload, 1), version="1.0.0")
    old, target = 0, 1
    if reverse:
        # O = B (newer, confirmed), A older and confirmed: the target is A
        bl = Bootloader(boot, m, ks)
        assert ok(bl.download(sign(ks, changed(payload, 2), 1, "1.0.1")))
        trial = Bootloader(boot, m, ks)
        assert trial.boot == 1 and trial.confirm() == 0
        old, target = 1, 0
    bl = Bootloader(boot, m, ks)
    assert bl.decision.rule == boot.lib.HDC_BOOT_RULE_CONFIRMED
    assert (bl.boot, bl.target) == (old, target)
    return Scenario(m, ks, m.snapshot(), old, target,
                    sign(ks, changed(payload, 3), target, "1.1.0"),
                    sign(ks, changed(payload, 4), target, "1.2.0"), block)


def update_ops(sc: Scenario) -> int:
    """Dry run: the erase and program operations of one whole update."""
    sc.medium.restore(sc.start)
    bl = sc.boot()
    before = sc.medium.ops
    assert ok(bl.download(sc.new_image, sc.block))
    return sc.medium.ops - before


def expect_boots(sc: Scenario, bl: Bootloader, version: str) -> None:
    assert bl.slots[bl.boot].header.version_code == image.version_code(version)


def second_update_succeeds(boot, sc: Scenario) -> None:
    bl = sc.boot()
    assert bl.ready and bl.target == sc.target, "the target is still T after the cut"
    assert ok(bl.download(sc.next_image, sc.block))
    after = sc.boot()
    assert after.decision.rule == boot.lib.HDC_BOOT_RULE_TRIAL and after.boot == sc.target
    expect_boots(sc, after, "1.2.0")


def cut_matrix(boot, sc: Scenario, label: str) -> None:
    total = update_ops(sc)
    pages = -(-len(sc.new_image) // bootcore.PAGE)
    assert total >= pages + 2            # erases, >= 1 program per block, H, I
    lib = boot.lib
    cases = 0
    for n in range(total + 1):
        for tear in (False, True):
            if n == total and tear:
                continue                 # nothing left to tear
            where = f"{label}: cut after {n}/{total} ops, tear={tear}"
            m = sc.medium
            m.restore(sc.start)
            bl = sc.boot()
            m.watch(SLOT_BASE[sc.old], SLOT_BYTES)
            m.cut_after(n, tear)
            steps = bl.download(sc.new_image, sc.block)
            assert ok(steps) == (n == total), where
            m.power_back()
            after = sc.boot()
            assert after.boot in (sc.old, sc.target), where
            if n < total:
                # H and I not both complete: T is no candidate, O boots as before
                assert after.boot == sc.old and after.decision.rule == lib.HDC_BOOT_RULE_CONFIRMED, where
                t = after.slots[sc.target]
                if t.candidate:
                    # only the old image T held before, and only if not even E1 began
                    assert n == 0 and not tear and t.header.version_code != image.version_code("1.1.0"), where
            else:
                assert after.boot == sc.target and after.decision.rule == lib.HDC_BOOT_RULE_TRIAL, where
                expect_boots(sc, after, "1.1.0")
            assert m.rf.watch_hits == 0, where              # no op ever touched O
            assert sc.outside_target_unchanged(), where
            second_update_succeeds(boot, sc)
            assert m.rf.watch_hits == 0, where
            cases += 1
    CASES_RUN[label] = cases
    print(f"\n{label}: {total} ops per update, {cases} cut cases")


def test_cut_at_every_op_of_an_update_of_the_native_drive(boot, tmp_path) -> None:
    ks = bootcore.new_keyset(boot)
    cut_matrix(boot, scenario(boot, ks, stripped_drive(tmp_path)), "hdc-drive")


def test_cut_at_every_op_of_an_update_of_the_stm32_image(boot) -> None:
    payload = stm32_payload()
    ks = bootcore.new_keyset(boot, hardware_id=image.HW_STM32G474_REV1)
    cut_matrix(boot, scenario(boot, ks, payload), "stm32 slot-B image")


@pytest.mark.parametrize("reverse,ecc,block", [
    (False, True, bootcore.BLOCK), (True, True, bootcore.BLOCK),
    (False, False, bootcore.BLOCK), (False, True, 1000),
], ids=["A-to-B", "B-to-A", "no-ecc-model", "1000-byte-blocks"])
def test_cut_at_every_op_of_a_small_update(boot, reverse: bool, ecc: bool, block: int) -> None:
    ks = bootcore.new_keyset(boot)
    payload = random.Random(7).randbytes(9001)      # not whole double words
    label = f"small reverse={reverse} ecc={ecc} block={block}"
    cut_matrix(boot, scenario(boot, ks, payload, reverse=reverse, ecc=ecc, block=block), label)


def test_a_transfer_that_stops_after_any_block_leaves_o(boot) -> None:
    """The tester (or the bus) goes away after block k: nothing committed, O boots."""
    ks = bootcore.new_keyset(boot)
    sc = scenario(boot, ks, random.Random(9).randbytes(20000))
    lib, blocks = boot.lib, -(-len(sc.new_image) // sc.block)
    for k in range(blocks + 1):
        sc.medium.restore(sc.start)
        bl = sc.boot()
        assert lib.hdc_boot_update_erase(bl.update, SLOT_BASE[1], len(sc.new_image)) == 0
        assert lib.hdc_boot_update_begin(bl.update, SLOT_BASE[1], len(sc.new_image)) == 0
        for i in range(k):
            chunk = sc.new_image[i * sc.block:(i + 1) * sc.block]
            assert lib.hdc_boot_update_block(bl.update, chunk, len(chunk)) == 0
        after = sc.boot()
        assert after.boot == 0 and not after.slots[1].candidate, k
        second_update_succeeds(boot, sc)
    CASES_RUN["stop after block k"] = blocks + 1


def installed(boot, sc: Scenario) -> tuple[bytes, bytes]:
    sc.medium.restore(sc.start)
    assert ok(sc.boot().download(sc.new_image, sc.block))
    return sc.medium.snapshot()


def test_cut_during_the_tried_mark(boot) -> None:
    ks = bootcore.new_keyset(boot)
    sc = scenario(boot, ks, random.Random(10).randbytes(5000))
    lib = boot.lib
    done = installed(boot, sc)
    for tear in (False, True):
        sc.medium.restore(done)
        sc.medium.cut_after(0, tear)
        bl = sc.boot()                       # power-on's tried write is cut
        assert bl.power_on_result != 0 and bl.boot == sc.old
        sc.medium.power_back()
        after = sc.boot()
        if tear:
            # a torn tried mark reads as tried: the trial counts as done, never repeated
            assert after.decision.rule == lib.HDC_BOOT_RULE_ROLLBACK and after.boot == sc.old
        else:
            # nothing was written: the fresh image gets its trial now
            assert after.decision.rule == lib.HDC_BOOT_RULE_TRIAL and after.boot == sc.target
        second_update_succeeds(boot, sc)
    CASES_RUN["cut during tried"] = 2


def test_cut_during_the_confirmed_mark(boot) -> None:
    ks = bootcore.new_keyset(boot)
    sc = scenario(boot, ks, random.Random(11).randbytes(5000))
    lib = boot.lib
    done = installed(boot, sc)
    for tear in (False, True, None):        # None: the confirm completes
        sc.medium.restore(done)
        trial = sc.boot()
        assert trial.decision.rule == lib.HDC_BOOT_RULE_TRIAL and trial.boot == sc.target
        if tear is not None:
            sc.medium.cut_after(0, tear)
        assert (trial.confirm() == 0) == (tear is None)
        sc.medium.power_back()
        after = sc.boot()
        if tear is None:
            assert after.decision.rule == lib.HDC_BOOT_RULE_CONFIRMED and after.boot == sc.target
            # from now on T is protected and O the target
            assert after.target == sc.old
        else:
            assert after.decision.rule == lib.HDC_BOOT_RULE_ROLLBACK and after.boot == sc.old
            assert after.decision.rolled_back_from == sc.target
            second_update_succeeds(boot, sc)
    CASES_RUN["cut during confirmed"] = 3


def test_never_confirmed_trial_rolls_back_on_the_next_reset(boot) -> None:
    ks = bootcore.new_keyset(boot)
    sc = scenario(boot, ks, random.Random(12).randbytes(5000))
    lib = boot.lib
    installed(boot, sc)
    assert sc.boot().boot == sc.target           # the trial (writes tried)
    for _ in range(3):                            # every later reset: O, nothing written
        ops = sc.medium.ops
        again = sc.boot()
        assert again.decision.rule == lib.HDC_BOOT_RULE_ROLLBACK and again.boot == sc.old
        assert sc.medium.ops == ops


def test_two_cuts_in_a_row(boot) -> None:
    """A cut (torn) during an update, and a second cut (torn) during the retry, at every pair
    of op counts: still O or T, T only after the retry's H and I, and a third update works."""
    ks = bootcore.new_keyset(boot)
    sc = scenario(boot, ks, random.Random(13).randbytes(4000))
    total = update_ops(sc)
    cases = 0
    for n1 in range(total):
        for n2 in range(total + 1):
            where = f"first cut after {n1}, second after {n2} of {total}"
            m = sc.medium
            m.restore(sc.start)
            m.watch(SLOT_BASE[sc.old], SLOT_BYTES)
            m.cut_after(n1, True)
            assert not ok(sc.boot().download(sc.new_image, sc.block)), where
            m.power_back()
            retry = sc.boot()
            assert retry.boot == sc.old, where
            m.cut_after(n2, n2 < total)
            assert ok(retry.download(sc.new_image, sc.block)) == (n2 == total), where
            m.power_back()
            after = sc.boot()
            assert after.boot == (sc.target if n2 == total else sc.old), where
            assert m.rf.watch_hits == 0 and sc.outside_target_unchanged(), where
            second_update_succeeds(boot, sc)
            cases += 1
    CASES_RUN["two cuts in a row"] = cases
    print(f"\ndouble fault: {total} ops per update, {cases} pairs")


def test_print_the_cases_run() -> None:
    """Not a check: the figures for the report (pytest -s shows them)."""
    print("\npower-cut cases run:", CASES_RUN, "total", sum(CASES_RUN.values()))
