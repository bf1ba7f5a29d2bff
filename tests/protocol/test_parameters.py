"""protocol/parameters.toml is the one table: the generated C is current, its defaults are the
core's, and the drive's stored form round-trips every parameter."""
from __future__ import annotations

import math

import pytest

import drivecore
from protocol.parameter_table import TableError, load_faults, load_parameters, table_id
from protocol.generate_params import DEFAULT_OUT, sources


def test_generated_parameter_code_is_current() -> None:
    for name, text in sources().items():
        assert (DEFAULT_OUT / name).read_text() == text, \
            f"{name} is stale: run `.venv/bin/python protocol/generate_params.py`"


def test_table_defaults_are_the_cores_paper_defaults() -> None:
    fw = drivecore.load("f32")
    ffi, lib = fw.ffi, fw.lib
    core = ffi.new("hdc_config *")
    lib.hdc_config_paper_defaults(core)
    core_limits = ffi.new("hdc_drive_limits *")
    lib.hdc_drive_default_limits(core, core_limits)
    table = ffi.new("hdc_config *")
    table_limits = ffi.new("hdc_drive_limits *")
    lib.hdc_params_defaults(table, table_limits)
    a, b = ffi.new("float *"), ffi.new("float *")
    for p in load_parameters():
        if p.read_only:
            continue
        assert lib.hdc_param_get(core, core_limits, p.id, a)
        assert lib.hdc_param_get(table, table_limits, p.id, b)
        assert math.isclose(a[0], b[0], rel_tol=2e-7), (p.name, a[0], b[0])
        assert b[0] == p.default


def test_the_drive_reports_the_hosts_table_id() -> None:
    lib = drivecore.load("f32").lib
    assert lib.HDC_PARAM_TABLE_ID == table_id()
    assert lib.HDC_PARAM_COUNT == len(load_parameters())


def test_stored_form_round_trips_and_refuses_a_bad_set() -> None:
    fw = drivecore.load("f32")
    ffi, lib = fw.ffi, fw.lib
    cfg, limits = ffi.new("hdc_config *"), ffi.new("hdc_drive_limits *")
    lib.hdc_params_defaults(cfg, limits)
    assert lib.hdc_params_write(cfg, limits, lib.HDC_PARAM_RHO1, 77.0, ffi.NULL) == 0
    buf = ffi.new("uint8_t[]", lib.HDC_PARAMS_STORED_BYTES)
    n = lib.hdc_params_serialise(cfg, limits, buf, lib.HDC_PARAMS_STORED_BYTES)
    assert n == 4 + 6 * sum(not p.read_only for p in load_parameters())
    out, out_limits = ffi.new("hdc_config *"), ffi.new("hdc_drive_limits *")
    lib.hdc_params_defaults(out, out_limits)
    assert lib.hdc_params_deserialise(buf, n, out, out_limits, ffi.NULL, ffi.NULL) == 0
    assert bytes(ffi.buffer(out)) == bytes(ffi.buffer(cfg))
    # a joint_ratio that does not divide 60000 is in range but refused as a whole set
    why = ffi.new("hdc_status *")
    assert lib.hdc_params_write(cfg, limits, lib.HDC_PARAM_JOINT_RATIO, 64.0, why) == 8
    assert why[0] == lib.HDC_E_JOINT_RATIO and cfg.joint_ratio == 10


def test_fault_table_is_the_drives_enum_and_refuses_a_bad_edit(tmp_path) -> None:
    lib = drivecore.load("f32").lib
    for fault in load_faults():
        assert getattr(lib, f"HDC_FAULT_{fault.name}") == fault.mask
        assert fault.meaning and fault.check, f"{fault.name} needs a meaning and a check"
    entry = '[[fault]]\nbit = {bit}\nname = "{name}"\nmeaning = "m"\ncheck = "c"\n'
    bad = {"twice.toml": entry.format(bit=1, name="A") + entry.format(bit=1, name="B"),
           "wide.toml": entry.format(bit=16, name="A"),
           "lower.toml": entry.format(bit=0, name="lost"),
           "short.toml": '[[fault]]\nbit = 0\nname = "A"\n',
           "word.toml": entry.format(bit='"low"', name="A")}
    for file, text in bad.items():
        (tmp_path / file).write_text(text)
        with pytest.raises(TableError):
            load_faults(tmp_path / file)
