"""Values with units as people type them (host.units, host.parameters.parse_value): converted
to the parameter's unit from protocol/parameters.toml, another dimension refused in words."""
from __future__ import annotations

import math
import re

import pytest

from host.parameters import ParamValueError, by_name, parse_value
from host.units import UnitError, UnitMismatch, dimension_words, to_unit


@pytest.mark.parametrize("text, unit, value", [
    ("10ms", "s", 0.01), ("10 ms", "s", 0.01), ("250 us", "s", 250e-6), ("0.01", "s", 0.01),
    ("50Nm", "N m", 50.0), ("50 N m", "N m", 50.0), ("50 N*m", "N m", 50.0),
    ("0.1 kN m", "N m", 100.0), ("10 kN/m", "N/m", 1e4), ("280 N s/m", "N s/m", 280.0),
    ("5 mm", "m", 0.005), ("2 cm", "m", 0.02), ("500 g", "kg", 0.5),
    ("1.2 kg m^2", "kg m^2", 1.2), ("180 deg", "rad", math.pi), ("3 cycles", "cycles", 3.0),
    ("33 Hz", "1/s", 33.0), ("9.81 m/s^2", "m/s^2", 9.81), ("-90deg", "rad", -math.pi / 2),
])
def test_a_value_with_a_unit_is_converted_to_the_quantity_s_unit(text, unit, value):
    assert to_unit(text, unit) == pytest.approx(value, rel=1e-12)


@pytest.mark.parametrize("text, unit, says", [
    ("5 N", "s", "'N' is a force; this takes s (a time)"),
    ("3 s", "N m", "'s' is a time; this takes N m (a torque)"),
    ("1 m", "", "this takes a plain number, no unit"),
    ("3 ms", "cycles", "'ms' is a time; this takes cycles (a number of cycles)"),
    ("2 rad/s", "m/s", "an angular rate; this takes m/s (a speed)"),
])
def test_another_dimension_is_refused_in_words(text, unit, says):
    with pytest.raises(UnitMismatch, match=re.escape(says)):
        to_unit(text, unit)


@pytest.mark.parametrize("text", ["10 foo", "1 N/m/s", "1 m/", "2 s^x"])
def test_an_unreadable_unit_says_what_is_read(text):
    with pytest.raises(UnitError):
        to_unit(text, "s")


def test_no_number_is_none_and_words_name_dimensions():
    assert to_unit("fast", "s") is None and to_unit("", "s") is None
    assert dimension_words("N s/m") == "a damping" and dimension_words("kg m^2") == "an inertia"


def test_set_reads_units_through_the_parameter_table():
    assert parse_value(by_name("ts"), "20ms") == pytest.approx(0.02)
    assert parse_value(by_name("tau_max1"), "50 N m") == 50.0
    with pytest.raises(ParamValueError, match=r"^ts: 'N' is a force; this takes s \(a time\)$"):
        parse_value(by_name("ts"), "5 N")
    with pytest.raises(ParamValueError, match="out of range: 0.0005 .. 0.1 s"):
        parse_value(by_name("ts"), "1 min")          # converted first, then range-checked
    assert parse_value(by_name("curvature_compensation"), "true") == 1.0
