"""The issue's acceptance point: a power cut at any moment of a save leaves the old set or the
new one, never a mix and never nothing, and the store keeps working after it.

Every operation a save makes (page erases, payload chunk programs, the header program) is
counted with a dry run; then, for every n from 0 to that count and with and without a torn
op, the medium is restored to the same starting image, the power is cut after n operations,
the save is attempted, the medium "reboots" and the store is loaded. The RAM medium's torn
ops are harsh (ram_flash.c): half a page erased and the rest partly, half the units of a
program written and the unit in flight arbitrary garbage."""
from __future__ import annotations

from dataclasses import dataclass

import pytest

import drivecore

from .medium import RamMedium, pattern


@dataclass(frozen=True)
class Case:
    page_size: int
    page_count: int
    write_unit: int
    old_len: int
    new_len: int
    ops: int            # erase + program operations of one save of NEW (asserted)

    @property
    def id(self) -> str:
        return (f"{self.page_size}x{self.page_count}/wu{self.write_unit}"
                f"/{self.old_len}->{self.new_len}")


CASES = [
    # 4 pages per slot, a shorter NEW: 4 erases + 5 chunks (301 B) + header
    Case(256, 8, 8, 700, 301, 4 + 5 + 1),
    # a longer NEW: 4 erases + 11 chunks (700 B) + header
    Case(256, 8, 8, 301, 700, 4 + 11 + 1),
    # the STM32G4's 2 KiB page, one per slot, the largest payload: 1 + 16 + 1
    Case(2048, 2, 8, 1000, 1024, 1 + 16 + 1),
    # 32-byte write units (header span 32): 8 erases + 4 chunks (250 B) + header
    Case(64, 16, 32, 100, 250, 8 + 4 + 1),
    # byte-wide medium, a NEW of one chunk and an empty OLD: 2 erases + 1 + header
    Case(128, 4, 1, 0, 60, 2 + 1 + 1),
]

OLD0 = 11   # pattern seeds: an older set, OLD, NEW and the later sets
OLD = 12
NEW = 13
NEW2 = 14
NEW3 = 15


def _medium_with_history(fw: drivecore.Firmware, c: Case) -> tuple[RamMedium, bytes]:
    """OLD as the newest copy, an older set in the other slot: both slots have history."""
    m = RamMedium(fw, c.page_size, c.page_count, c.write_unit)
    assert m.save(pattern(c.old_len + 7, OLD0)[:max(0, c.old_len - 3)]) == fw.lib.HDC_STORE_OK
    assert m.save(pattern(c.old_len, OLD)) == fw.lib.HDC_STORE_OK
    return m, m.image()


def _ops_of_one_save(m: RamMedium, image: bytes, payload: bytes) -> int:
    m.restore(image)
    before = m.ops
    assert m.save(payload) == m.lib.HDC_STORE_OK
    n = m.ops - before
    m.restore(image)
    return n


@pytest.mark.parametrize("c", CASES, ids=lambda c: c.id)
def test_power_cut_at_every_operation_of_a_save(fw: drivecore.Firmware, c: Case) -> None:
    lib = fw.lib
    m, image = _medium_with_history(fw, c)
    old, new = pattern(c.old_len, OLD), pattern(c.new_len, NEW)
    old_seq = 2
    ops = _ops_of_one_save(m, image, new)
    assert ops == c.ops
    seen = set()
    for n in range(ops + 1):
        for tear in (False, True):
            m.restore(image)
            m.cut_after(n, tear)
            st = m.save(new)
            m.reboot()
            got_st, got, seq = m.load()
            where = f"cut after {n}/{ops} ops, tear={tear}"
            assert got_st == lib.HDC_STORE_OK, where            # never EMPTY, never an error
            assert (got, seq) in ((old, old_seq), (new, old_seq + 1)), where   # never a mix
            if n >= ops:
                assert st == lib.HDC_STORE_OK and (got, seq) == (new, old_seq + 1), where
            else:
                # the header is the last op, so a save that did not finish is not valid:
                # strictly the old set (a torn header never passes the CRC here)
                assert st == lib.HDC_STORE_E_IO and got == old, where
            seen.add(got == new)
            # the store keeps working: the next save succeeds, loads, and so does another
            assert m.save(pattern(c.new_len, NEW2)) == lib.HDC_STORE_OK, where
            assert m.load() == (lib.HDC_STORE_OK, pattern(c.new_len, NEW2), seq + 1), where
            assert m.save(pattern(c.old_len, NEW3)) == lib.HDC_STORE_OK, where
            assert m.load() == (lib.HDC_STORE_OK, pattern(c.old_len, NEW3), seq + 2), where
    assert seen == {False, True}


@pytest.mark.parametrize("c", CASES, ids=lambda c: c.id)
def test_power_cut_during_the_first_save(fw: drivecore.Firmware, c: Case) -> None:
    lib = fw.lib
    m = RamMedium(fw, c.page_size, c.page_count, c.write_unit)
    blank = m.image()
    new = pattern(c.new_len, NEW)
    ops = _ops_of_one_save(m, blank, new)
    assert ops == c.ops
    for n in range(ops + 1):
        for tear in (False, True):
            m.restore(blank)
            m.cut_after(n, tear)
            st = m.save(new)
            m.reboot()
            where = f"cut after {n}/{ops} ops, tear={tear}"
            if n >= ops:
                assert st == lib.HDC_STORE_OK
                assert m.load() == (lib.HDC_STORE_OK, new, 1), where
            else:
                assert st == lib.HDC_STORE_E_IO
                assert m.load()[0] == lib.HDC_STORE_EMPTY, where     # defaults, not garbage
            assert m.save(pattern(c.old_len, NEW2)) == lib.HDC_STORE_OK, where
            expected_seq = 2 if n >= ops else 1
            assert m.load() == (lib.HDC_STORE_OK, pattern(c.old_len, NEW2), expected_seq), where


def test_power_cut_again_during_the_save_after_a_torn_one(fw: drivecore.Firmware) -> None:
    """Two faults in a row: a torn save, then a cut in the save that follows it, at every
    pair of operations. The old set must survive both until a save completes."""
    lib = fw.lib
    c = CASES[0]
    m, image = _medium_with_history(fw, c)
    old, new, new2 = (pattern(c.old_len, OLD), pattern(c.new_len, NEW),
                      pattern(c.old_len, NEW2))
    ops1 = _ops_of_one_save(m, image, new)
    cases = 0
    for n1 in range(ops1):
        for tear1 in (False, True):
            m.restore(image)
            m.cut_after(n1, tear1)
            assert m.save(new) == lib.HDC_STORE_E_IO
            m.reboot()
            torn = m.image()
            before = m.ops
            assert m.save(new2) == lib.HDC_STORE_OK
            ops2 = m.ops - before
            assert ops2 == 4 + -(-c.old_len // 64) + 1       # erases, chunks of NEW2, header
            for n2 in range(ops2 + 1):
                for tear2 in (False, True):
                    m.restore(torn)
                    m.cut_after(n2, tear2)
                    st = m.save(new2)
                    m.reboot()
                    where = f"cuts after {n1} (tear={tear1}) then {n2}/{ops2} (tear={tear2})"
                    expected = (new2, 3) if n2 >= ops2 else (old, 2)
                    assert st == (lib.HDC_STORE_OK if n2 >= ops2 else lib.HDC_STORE_E_IO), where
                    assert m.load() == (lib.HDC_STORE_OK, *expected), where
                    cases += 1
    assert cases > 500


@pytest.mark.parametrize("newest_in", ["A", "B"])
def test_power_cut_during_a_factory_erase_never_rolls_back(fw: drivecore.Firmware,
                                                           newest_in: str) -> None:
    """A cut erase leaves the newest set or nothing: never the older set coming back."""
    lib = fw.lib
    m = RamMedium(fw, 256, 8, 8)
    sets = [pattern(100, k) for k in range(3 if newest_in == "A" else 2)]
    for s in sets:
        assert m.save(s) == lib.HDC_STORE_OK
    newest, seq = sets[-1], len(sets)
    image = m.image()
    ops = m.page_count
    for n in range(ops + 1):
        for tear in (False, True):
            m.restore(image)
            m.cut_after(n, tear)
            st = m.erase()
            m.reboot()
            result = m.load()
            where = f"cut after {n}/{ops} ops, tear={tear}"
            assert result in ((lib.HDC_STORE_OK, newest, seq), (lib.HDC_STORE_EMPTY, b"", 0)), where
            if n >= ops:
                assert st == lib.HDC_STORE_OK and m.image() == b"\xff" * m.size
            if n >= 2:              # both header pages are gone after the first two erases
                assert result[0] == lib.HDC_STORE_EMPTY, where
