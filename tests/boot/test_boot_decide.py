"""The boot decision (design 3.2) over every combination of two slots: each slot built in
flash as EMPTY, DAMAGED (hash, signature, ECC, magic), FOREIGN (hardware id, load address) or
VALID, with each of its three marks erased, set, torn or unreadable (ECC); classified by the C
core, decided by the C core, compared with the rules written out here, and checked for the
properties the power-cut argument needs: only a verified, installed image boots; a
never-confirmed trial is never booted again while a confirmed image exists; the target is
never the protected slot; and power-on writes at most one mark, only for a trial boot."""
from __future__ import annotations

import itertools
import os
from dataclasses import dataclass

import pytest

from host.flash import image

from .bootcore import SLOT_BASE, Bootloader, RamArray, sign

CLASSES = ["empty", "damaged-hash", "damaged-signature", "damaged-ecc", "damaged-magic",
           "foreign-hardware", "foreign-slot", "valid"]
MARKS = ["none", "set", "torn", "ecc"]
SEQ = 5


@dataclass(frozen=True)
class SlotState:
    cls: str
    installed: str
    tried: str
    confirmed: str

    @property
    def candidate(self) -> bool:
        return self.cls == "valid" and self.installed == "set"

    @property
    def is_tried(self) -> bool:            # torn or unreadable count as tried
        return self.tried != "none"

    @property
    def is_confirmed(self) -> bool:        # only the exact constant
        return self.confirmed == "set"


ALL_STATES = [SlotState(c, i, t, f) for c in CLASSES for i, t, f in itertools.product(MARKS, repeat=3)]


def mark_bytes(which: str, how: str, seq: int) -> bytes | None:
    full = {"installed": image.installed_mark(seq), "tried": image.TRIED_VALUE,
            "confirmed": image.CONFIRMED_VALUE}[which]
    if how == "none":
        return None
    if how == "torn":                      # a program cut half-way: some bits of the unit only
        return full[:4] + bytes(b & 0x5A for b in full[4:])
    return full


def build(m: RamArray, ks, slot: int, st: SlotState, payload: bytes, seq: int = SEQ) -> None:
    base = SLOT_BASE[slot]
    if st.cls != "empty":
        img = bytearray({
            "foreign-hardware": lambda: sign(ks, payload, slot, hardware_id=image.HW_STM32G474_REV1),
            "foreign-slot": lambda: sign(ks, payload, 1 - slot),
        }.get(st.cls, lambda: sign(ks, payload, slot))())
        if st.cls == "damaged-hash":
            img[600] ^= 0x01
        elif st.cls == "damaged-signature":
            img[0x20] ^= 0x01               # the payload hash field: signature no longer matches
        elif st.cls == "damaged-magic":
            img[1] ^= 0x10
        m.write(base, bytes(img))
        if st.cls == "damaged-ecc":
            m.mark_ecc(base + 0x10)
    offsets = {"installed": image.MARK_INSTALLED, "tried": image.MARK_TRIED,
               "confirmed": image.MARK_CONFIRMED}
    for which, how in (("installed", st.installed), ("tried", st.tried), ("confirmed", st.confirmed)):
        value = mark_bytes(which, how, seq)
        if value is not None:
            m.write(base + offsets[which], value)
            if how == "ecc":
                m.mark_ecc(base + offsets[which])


def expected(states: tuple[SlotState, SlotState], seqs: tuple[int, int]) -> tuple[str, int | None, int | None, int]:
    """(rule, boot, protected, target) by the rules of design 3.2, written out independently."""
    def newer(a: int, b: int) -> bool:
        d = (a - b) & 0xFFFFFFFF
        return d != 0 and d < 0x80000000

    def newest(idx: list[int]) -> int | None:
        if not idx:
            return None
        if len(idx) == 2:
            return 1 if newer(seqs[1], seqs[0]) else 0
        return idx[0]

    cands = [i for i in (0, 1) if states[i].candidate]
    n = newest(cands)
    c = newest([i for i in cands if states[i].is_confirmed])
    if n is None:
        return "NO_IMAGE", None, None, 0
    if states[n].is_confirmed:
        rule, boot = "CONFIRMED", n
    elif not states[n].is_tried:
        rule, boot = "TRIAL", n
    elif c is not None:
        rule, boot = "ROLLBACK", c
    else:
        rule, boot = "DEGRADED", n
    protected = c if c is not None else boot
    return rule, boot, protected, 1 - protected


@pytest.fixture(scope="module")
def infos(boot, keyset):
    """Every slot state, built in flash and classified by C, for slot A and for slot B."""
    payload = os.urandom(3000)
    m = RamArray(boot)
    erased = m.snapshot()
    out: dict[tuple[int, SlotState], object] = {}
    for slot in (0, 1):
        for st in ALL_STATES:
            m.restore(erased)
            build(m, keyset, slot, st, payload)
            info = boot.ffi.new("hdc_boot_slot_info *")
            boot.lib.hdc_boot_classify(m.flash, keyset.config, slot, info)
            out[(slot, st)] = info
    return out


def test_every_slot_state_classifies_as_the_design_says(boot, infos) -> None:
    lib = boot.lib
    cls_of = {"empty": lib.HDC_BOOT_EMPTY, "valid": lib.HDC_BOOT_VALID,
              "foreign-hardware": lib.HDC_BOOT_FOREIGN, "foreign-slot": lib.HDC_BOOT_FOREIGN}
    for (slot, st), info in infos.items():
        where = f"slot {slot} {st}"
        assert info.cls == cls_of.get(st.cls, lib.HDC_BOOT_DAMAGED), where
        assert bool(info.candidate) == st.candidate, where
        assert bool(info.tried) == st.is_tried, where
        assert bool(info.confirmed) == st.is_confirmed, where
        if st.candidate:
            assert info.sequence == SEQ and info.reason == 0, where
    assert len(infos) == 2 * len(CLASSES) * len(MARKS) ** 3 == 1024


RULES = ["CONFIRMED", "TRIAL", "ROLLBACK", "DEGRADED", "NO_IMAGE"]


def test_every_pair_of_slot_states_decides_by_the_rules(boot, infos) -> None:
    ffi, lib = boot.ffi, boot.lib
    pair = ffi.new("hdc_boot_slot_info[2]")
    size = ffi.sizeof("hdc_boot_slot_info")
    seen = {r: 0 for r in RULES}
    relations = [(SEQ, SEQ), (1, 2), (2, 1), (0xFFFFFFFF, 0), (0, 0xFFFFFFFF), (0x7FFFFFFF, 0xFFFFFFFF)]
    cases = 0
    for a, b in itertools.product(ALL_STATES, repeat=2):
        ffi.memmove(pair, infos[(0, a)], size)
        ffi.memmove(pair + 1, infos[(1, b)], size)
        for seqs in (relations if a.candidate and b.candidate else [(SEQ, SEQ)]):
            pair[0].sequence, pair[1].sequence = seqs
            d = lib.hdc_boot_decide(pair)
            rule, boot_slot, protected, target = expected((a, b), seqs)
            where = f"A={a} B={b} seq={seqs}"
            assert RULES[d.rule] == rule, where
            assert d.boot == (-1 if boot_slot is None else boot_slot), where
            assert d.protected_slot == (-1 if protected is None else protected), where
            assert d.target == target, where
            # properties
            assert d.target != d.protected_slot and d.target in (0, 1), where
            assert d.write_tried == (rule == "TRIAL"), where
            if d.boot >= 0:
                assert pair[d.boot].candidate, where              # only verified + installed
                assert pair[d.boot].cls == lib.HDC_BOOT_VALID, where
            if any(pair[i].candidate and pair[i].confirmed for i in (0, 1)):
                # a confirmed image exists: boot a confirmed one or give a fresh image its trial
                assert pair[d.boot].confirmed or rule == "TRIAL", where
                assert pair[d.protected_slot].confirmed, where
            if rule == "ROLLBACK":
                assert d.rolled_back_from == 1 - d.boot, where
            seen[rule] += 1
            cases += 1
    assert all(seen.values()), seen
    print(f"\n{cases} decisions: {seen}")


POWER_ON_STATES = [SlotState(c, i, t, f) for c in ("empty", "damaged-hash", "foreign-hardware", "valid")
                   for i in ("none", "set", "torn") for t in ("none", "set")
                   for f in ("none", "set", "torn")]


def test_power_on_writes_only_the_tried_mark_of_a_trial(boot, keyset) -> None:
    """On flash: the rollback, confirmed, degraded and no-image paths write nothing; a trial
    writes exactly its tried mark (one program, in the booted slot's header page)."""
    payload = os.urandom(1500)
    m = RamArray(boot)
    erased = m.snapshot()
    count = 0
    for a, b in itertools.product(POWER_ON_STATES, repeat=2):
        m.restore(erased)
        build(m, keyset, 0, a, payload, seq=3)
        build(m, keyset, 1, b, payload, seq=4)
        before, ops = m.snapshot(), m.ops
        bl = Bootloader(boot, m, keyset)
        rule, boot_slot, _, target = expected((a, b), (3, 4))
        where = f"A={a} B={b}"
        assert RULES[bl.decision.rule] == rule and bl.power_on_result == 0, where
        if rule == "TRIAL":
            assert m.ops - ops == 1, where
            base = SLOT_BASE[boot_slot]
            assert m.read(base + image.MARK_TRIED, 8) == image.TRIED_VALUE, where
            after, at = m.snapshot()[0], base + image.MARK_TRIED - 0x08000000
            assert after[:at] == before[0][:at] and after[at + 8:] == before[0][at + 8:], where
            assert bl.slots[boot_slot].tried
        else:
            assert m.ops == ops and m.snapshot() == before, where
        assert bl.ready and bl.target == target, where
        count += 1
    assert count == len(POWER_ON_STATES) ** 2


def test_a_trial_whose_tried_mark_cannot_be_written_is_not_booted_as_a_trial(boot, keyset) -> None:
    """If the tried write fails, booting the trial anyway could repeat it for ever: power-on
    rolls back to the confirmed image (or boots the trial degraded if there is none)."""
    payload = os.urandom(1000)
    old = SlotState("valid", "set", "set", "set")
    new = SlotState("valid", "set", "none", "none")
    for tear in (False, True):
        m = RamArray(boot)
        build(m, keyset, 0, old, payload, seq=1)
        build(m, keyset, 1, new, payload, seq=2)
        m.cut_after(0, tear)
        bl = Bootloader(boot, m, keyset)
        assert bl.power_on_result != 0
        assert RULES[bl.decision.rule] == "ROLLBACK" and bl.boot == 0 and bl.target == 1
        m2 = RamArray(boot)
        build(m2, keyset, 1, new, payload, seq=2)
        m2.cut_after(0, tear)
        bl = Bootloader(boot, m2, keyset)
        assert RULES[bl.decision.rule] == "DEGRADED" and bl.boot == 1 and bl.target == 0
