"""Acceptance 2 at process level: the power is cut (the drive's process SIGKILLed) at every
flash operation of an update and at every transfer block, and afterwards the drive always
boots a valid image, the old or the new one, the one the design's table says (docs/design/
flash_over_can.md 3.3); then a fresh update completes.

The update is that of the probe image (firmware/ports/linux/boot/probe_app.c: the drive's UDS
and confirm without the drive, 16 blocks) so the whole matrix stays quick; the real hdc-drive
is cut at a few points of its own update (its first, middle and last block; the header, the
commit, the tried and the confirmed mark). The starting state is a drive that rolled back from
a failed trial: slot A holds N (confirmed), slot B an installed, tried, never confirmed image,
so the erase of B cuts through a real image.

A cut at flash op k: hdc-boot (and the image it execs) counts its erase/program ops and
SIGKILLs itself at op k, which is left undone or, torn, half done (firmware/ports/linux/
boot_cut.h). A cut at block k: the host's on_block hook SIGKILLs the process just before, or
just after, TransferData k was answered."""
from __future__ import annotations

import re
import time
from dataclasses import dataclass
from pathlib import Path

import pytest

from host.flash import dids, factory, image

from .process_bench import (DRIVE_ARGS, HANG_GUARD_S, BootBench, FlashError, PowerCut,
                            await_application, client_for, flash_ops, flasher_for, images,
                            write_after_rollback)

SLOT_B_START = factory.slot_offset(1)                    # medium offsets of slot B
SLOT_B_END = SLOT_B_START + image.SLOT_BYTES
SLOT_B_FIRST_PAGE = SLOT_B_START // factory.PAGE_BYTES    # and its pages (2 KiB)
SLOT_B_LAST_PAGE = SLOT_B_END // factory.PAGE_BYTES - 1
B_HEADER = f"0x{SLOT_B_START:05X}"                       # "0x40000", as the trace prints it


@dataclass(frozen=True)
class Update:
    """One image's update as the flash sees it: its ops (1-based) and where the marks are."""
    ops: list[str]
    header: int      # program of the 192 signed header bytes (H)
    installed: int   # the commit (I)
    tried: int       # the next boot's trial mark (A)
    confirmed: int   # the image's confirm (C)
    blocks: int


@dataclass(frozen=True)
class Case:
    name: str
    cut_op: int | None = None      # the op at which the power goes (1-based)
    tear: bool = False
    block: int | None = None       # or the block around which it goes
    phase: str = "before"
    fresh_update: bool = False


def op_index(ops: list[str], pattern: str) -> int:
    hits = [i + 1 for i, op in enumerate(ops) if re.fullmatch(pattern, op)]
    assert len(hits) == 1, f"{pattern!r} in {ops}"
    return hits[0]


def dry_run(tmp: Path, old: str, failed: str, new: str, *, plant: bool) -> Update:
    """The whole update once, every op traced: the matrix's map."""
    flash = tmp / "flash.bin"
    write_after_rollback(flash, old, failed)
    with BootBench(flash, log=tmp / "boot.log", image_args=DRIVE_ARGS) as bench:
        bench.power_on(flash_trace=True)
        if plant:
            bench.start_plant()
        with client_for(bench) as client:
            result = flasher_for(client, bench).update(images(new), wait_confirmed_s=HANG_GUARD_S)
        ops = flash_ops(bench.log_text())
    assert result.slot == "B" and result.confirmed
    mark = {name: f"0x{SLOT_B_START + off:05X}" for name, off in (
        ("installed", image.MARK_INSTALLED), ("tried", image.MARK_TRIED),
        ("confirmed", image.MARK_CONFIRMED))}
    return Update(ops, op_index(ops, rf"program 192 bytes at {B_HEADER}"),
                  op_index(ops, rf"program 8 bytes at {mark['installed']}"),
                  op_index(ops, rf"program 8 bytes at {mark['tried']}"),
                  op_index(ops, rf"program 8 bytes at {mark['confirmed']}"), result.blocks)


@pytest.fixture(scope="module")
def probe_update(tmp_path_factory: pytest.TempPathFactory) -> Update:
    return dry_run(tmp_path_factory.mktemp("dry-probe"), "probe_n", "probe_n1_never_confirm",
                   "probe_n1", plant=False)


@pytest.fixture(scope="module")
def drive_update(tmp_path_factory: pytest.TempPathFactory) -> Update:
    return dry_run(tmp_path_factory.mktemp("dry-drive"), "drive_n", "drive_n1_never_confirm",
                   "drive_n1", plant=True)


def expected_boot(u: Update, case: Case) -> tuple[str, str]:
    """(slot, rule) the design's table gives after the cut (3.3): the old image in A until the
    commit I is complete; after it B as a trial; a cut at or after the tried mark, if that mark
    is (torn) in flash, means B was tried and never confirmed: back to A."""
    if case.cut_op is None or case.cut_op <= u.installed:
        # before E1 took effect B is still the rolled-back trial; after it, debris: either way A
        return "A", "confirmed|rollback"
    if case.cut_op == u.tried and not case.tear:
        return "B", "trial"               # the tried mark never reached flash: a fresh trial
    return "A", "rollback"                # tried (torn counts), never confirmed


def run_case(tmp: Path, u: Update, case: Case, *, old: str, failed: str, new: str,
             old_version: str, new_version: str, plant: bool) -> list[str]:
    """One power cut and what must hold after it; the failures found (empty: it held)."""
    flash = tmp / f"{case.name}.bin"
    write_after_rollback(flash, old, failed)
    problems: list[str] = []
    with BootBench(flash, log=tmp / f"{case.name}.log", image_args=DRIVE_ARGS) as bench:
        def on_block(index: int, phase: str) -> None:
            if index == case.block and phase == case.phase:
                bench.power_cut()
                raise PowerCut(f"cut {phase} block {index}")
        bench.power_on(cut_after_ops=None if case.cut_op is None else case.cut_op - 1,
                       tear=case.tear)
        if plant:
            bench.start_plant()
        with client_for(bench) as client:
            try:
                flasher_for(client, bench, on_block=on_block).update(
                    images(new), wait_confirmed_s=HANG_GUARD_S)
                problems.append("the update ran through: no cut happened")
            except (FlashError, PowerCut):
                pass
            rc = bench.wait_exit(HANG_GUARD_S) if bench.alive else bench.proc.returncode
            if rc != -9:
                problems.append(f"the process ended with {rc}, not by the cut's SIGKILL")
            bench.stop_plant()
            decision = bench.decide()
            slot, rules = expected_boot(u, case)
            if decision["boot"] != slot or not re.fullmatch(rules, decision["rule"]):
                problems.append(f"decision {decision['rule']} slot {decision['boot']}, "
                                f"expected {rules} slot {slot}")
            # the real boot: the process comes up and the image answers
            bench.power_on()
            if plant:
                bench.start_plant()
            version, state = await_application(client)
            want = old_version if slot == "A" else new_version
            if (state.running, version) != (slot, want):
                problems.append(f"booted {version!r} from slot {state.running}, expected {want!r} "
                                f"from {slot}")
            if case.fresh_update:
                result = flasher_for(client, bench).update(images(new),
                                                           wait_confirmed_s=HANG_GUARD_S)
                if (result.version_after, result.state.state) != (new_version, dids.RunState.CONFIRMED):
                    problems.append(f"the fresh update ended at {result.version_after!r}, "
                                    f"{result.state.state.name}")
    return [f"{case.name}: {p}" for p in problems]


def op_cases(u: Update, ops_wanted: list[int] | None = None) -> list[Case]:
    fresh = {1, 2, u.header - 1, u.header, u.installed, u.tried, u.confirmed}
    first_program = next(i + 1 for i, op in enumerate(u.ops) if op.startswith("program"))
    fresh |= {first_program - 1, first_program}
    cases = []
    for k in ops_wanted or range(1, len(u.ops) + 1):
        label = re.sub(r"[^a-z0-9]+", "-", u.ops[k - 1].lower()).strip("-")
        for tear in (False, True):
            cases.append(Case(f"op{k:02d}-{label}{'-torn' if tear else ''}", cut_op=k, tear=tear,
                              fresh_update=k in fresh))
    return cases


def block_cases(blocks: int, wanted: list[int] | None = None) -> list[Case]:
    edges = {0, blocks - 1}
    return [Case(f"block{b:02d}-{phase}", block=b, phase=phase, fresh_update=b in edges)
            for b in (wanted if wanted is not None else range(blocks))
            for phase in ("before", "after")]


def test_every_op_of_the_update_stays_inside_the_target_slot(probe_update: Update) -> None:
    """No operation writes the running slot A (nor the bootloader's pages or the store): the
    invariant the whole table rests on; and the header page of B is erased first."""
    assert probe_update.ops[0] == f"erase page {SLOT_B_FIRST_PAGE}"
    for op in probe_update.ops:
        if m := re.fullmatch(r"erase page (\d+)", op):
            assert SLOT_B_FIRST_PAGE <= int(m.group(1)) <= SLOT_B_LAST_PAGE, op
        else:
            m = re.fullmatch(r"program (\d+) bytes at 0x([0-9A-F]+)", op)
            assert m, op
            start = int(m.group(2), 16)
            assert SLOT_B_START <= start and start + int(m.group(1)) <= SLOT_B_END, op
    # H, then the commit, then (next boot) tried, then (the image) confirmed: the last four
    assert (probe_update.header, probe_update.installed, probe_update.tried,
            probe_update.confirmed) == tuple(range(len(probe_update.ops) - 3, len(probe_update.ops) + 1))


def test_a_power_cut_at_every_flash_op_of_the_probe_update(probe_update: Update, tmp_path: Path) -> None:
    t0 = time.monotonic()
    cases = op_cases(probe_update)
    failures = [f for c in cases for f in run_case(
        tmp_path, probe_update, c, old="probe_n", failed="probe_n1_never_confirm", new="probe_n1",
        old_version="1.0.0+probe", new_version="1.1.0+probe", plant=False)]
    print(f"\npower cut at every flash op: {len(cases)} cases ({len(probe_update.ops)} ops, "
          f"undone and torn), {sum(c.fresh_update for c in cases)} followed by a fresh update, "
          f"{time.monotonic() - t0:.0f} s")
    assert not failures, "\n".join(failures)


def test_a_power_cut_around_every_transfer_block_of_the_probe_update(probe_update: Update,
                                                                     tmp_path: Path) -> None:
    t0 = time.monotonic()
    cases = block_cases(probe_update.blocks)
    failures = [f for c in cases for f in run_case(
        tmp_path, probe_update, c, old="probe_n", failed="probe_n1_never_confirm", new="probe_n1",
        old_version="1.0.0+probe", new_version="1.1.0+probe", plant=False)]
    print(f"\npower cut around every block: {len(cases)} cases ({probe_update.blocks} blocks, "
          f"before and after each answer), {time.monotonic() - t0:.0f} s")
    assert not failures, "\n".join(failures)


def test_power_cuts_in_the_real_drive_update(drive_update: Update, tmp_path: Path) -> None:
    """hdc-drive itself: first, middle and last block; H, the commit, tried, confirmed."""
    u = drive_update
    cases = block_cases(u.blocks, [0, u.blocks // 2, u.blocks - 1])
    cases = [c for c in cases if c.phase == "before"]
    cases += [Case("drive-header-torn", cut_op=u.header, tear=True, fresh_update=True),
              Case("drive-commit-torn", cut_op=u.installed, tear=True),
              Case("drive-commit", cut_op=u.installed),
              Case("drive-tried", cut_op=u.tried),
              Case("drive-tried-torn", cut_op=u.tried, tear=True),
              Case("drive-confirmed-torn", cut_op=u.confirmed, tear=True, fresh_update=True)]
    failures = [f for c in cases for f in run_case(
        tmp_path, u, c, old="drive_n", failed="drive_n1_never_confirm", new="drive_n1",
        old_version="1.0.0+drive", new_version="1.1.0+drive", plant=True)]
    assert not failures, "\n".join(failures)
