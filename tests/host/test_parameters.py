"""host.parameters.parse_value: what a person types becomes the wire value, or a refusal that
says what the parameter takes (never an OverflowError from the float32 rounding)."""
from __future__ import annotations

import pytest

from host.parameters import ParamValueError, all_params, by_name, parse_value


def test_every_bound_typed_as_the_table_writes_it_is_taken() -> None:
    """The range check is on the float32 the value travels as: 0.0005 (ts's minimum, which is
    0.000500000024 in float32) is in range, as typed."""
    for p in all_params():
        if p.type == "f32" and not p.read_only:
            for bound in (p.min, p.max):
                assert parse_value(p, f"{bound:.7g}") == bound, p.name


@pytest.mark.parametrize("typed, says", [
    ("1e39", "rho1 = 1e39 is out of range"),          # beyond float32: no OverflowError
    ("-3.5e38", "rho1 = -3.5e38 is out of range"),
    ("1" * 400, "is out of range"),
    ("8_0", "rho1 takes a number"),
    ("\uff18\uff10", "rho1 takes a number"),          # full-width digits
    ("\u0668\u0660", "rho1 takes a number"),          # Arabic-Indic digits
    ("infinity", "rho1 takes a number"),
    ("0x50", "rho1 takes a number"),
])
def test_what_is_not_a_plain_number_in_range_is_refused(typed: str, says: str) -> None:
    with pytest.raises(ParamValueError, match=says):
        parse_value(by_name("rho1"), typed)


def test_plain_numbers_are_taken() -> None:
    rho1 = by_name("rho1")
    assert [parse_value(rho1, t) for t in ("80", " 80 ", "+8e1", "80.", ".5", "1e-50")] == \
        [80.0, 80.0, 80.0, 80.0, 0.5, 0.0]
    assert parse_value(by_name("joint_ratio"), "1e1") == 10.0
