"""dump / load files: what is dumped loads back to the same wire values, and a file with one
bad entry loads nothing and names every problem."""
from __future__ import annotations

import pytest

from host.parameter_file import ParameterFileError, dump_text, read_dump
from host.parameters import all_params, by_name, table_id


def _values() -> dict:
    vals = {p: p.default for p in all_params() if not p.read_only}
    vals[by_name("rho1")] = 80.0
    vals[by_name("ts")] = by_name("ts").default          # a float32 like 0.0099999998
    vals[by_name("law")] = 1.0                           # continuous
    vals[by_name("joint_rate_mapping")] = 1.0            # a bool
    return vals


def test_a_dump_loads_back_to_the_same_wire_values(tmp_path):
    vals = _values()
    path = tmp_path / "tuned.toml"
    path.write_text(dump_text(vals, "test"))
    pairs, warnings = read_dump(path)
    assert dict(pairs) == vals and warnings == []
    text = path.read_text()
    assert 'law                          = "continuous"' in text
    assert "ts                           = 0.01 " in text     # the shortest float32 text
    assert f'table_id = "0x{table_id():04X}"' in text


def test_one_bad_entry_loads_nothing_and_every_problem_is_named(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text('[parameters]\nrho1 = 900\nnope = 1\nlaw = "sideways"\nrho2 = 90\n'
                    'param_table_id = 1\n')
    with pytest.raises(ParameterFileError) as e:
        read_dump(path)
    text = str(e.value)
    assert "nothing loaded, 4 bad entries" in text
    for what in ("rho1 = 900 is out of range: 0 .. 500 N m", "no parameter 'nope'",
                 "law takes deadbeat | continuous", "param_table_id is read-only"):
        assert what in text, text


def test_a_partial_file_from_another_table_warns_and_loads_by_name(tmp_path):
    path = tmp_path / "old.toml"
    path.write_text('table_id = "0x1234"\n[parameters]\nRHO2 = 90.0\n')
    pairs, warnings = read_dump(path)
    assert pairs == [(by_name("rho2"), 90.0)]
    assert any("0x1234" in w for w in warnings)
    assert any("not in the file keep their values" in w for w in warnings)


def test_files_that_are_not_dumps_say_so(tmp_path):
    with pytest.raises(ParameterFileError, match="no such file"):
        read_dump(tmp_path / "missing.toml")
    (tmp_path / "x.toml").write_text("rho1 = = 3\n")
    with pytest.raises(ParameterFileError, match="not TOML"):
        read_dump(tmp_path / "x.toml")
    (tmp_path / "y.toml").write_text("rho1 = 3\n")
    with pytest.raises(ParameterFileError, match=r"no \[parameters\] table"):
        read_dump(tmp_path / "y.toml")
