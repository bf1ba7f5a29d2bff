"""The generated C pack/unpack (through cffi) and the host's cantools codec agree on every
message, in both directions, E2E included."""
from __future__ import annotations

import random

import can
import pytest

from protocol.codec import E2E_SIGNALS, E2EStatus, Protocol, e2e_config

from .test_e2e_c import NAMES, c_check, c_protect, cfg_of, new_rx

FLOAT32_EPS = 1.1920929e-07


def c_name(message_name: str) -> str:
    return f"hdc_can_{message_name.lower()}"


def random_values(message, rng: random.Random, margin_lsb: float = 0.0) -> dict[str, float]:
    """A value for every signal a caller gives (not crc, counter, or the `cycle` a cycle-bound
    frame carries: the E2E sender sets those)."""
    values: dict[str, float] = {}
    for s in message.signals:
        if s.name in E2E_SIGNALS or s.name == "cycle" and e2e_config(message).cycle_stamp_byte:
            continue
        if s.is_float:
            values[s.name] = rng.choice([rng.uniform(-1e3, 1e3), rng.uniform(-1e30, 1e30), 0.0])
        elif s.scale == 1:
            values[s.name] = rng.randint(int(s.minimum), int(s.maximum))
        else:
            m = margin_lsb * s.scale
            values[s.name] = rng.uniform(s.minimum + m, s.maximum - m)
    return values


def physical_tolerance(signal, value: float) -> float:
    """Quantisation (half an LSB) plus float32 rounding of the C side's arithmetic."""
    if signal.is_float:
        return abs(value) * FLOAT32_EPS
    return signal.scale / 2 + 4 * FLOAT32_EPS * max(abs(value), abs(signal.maximum))


@pytest.mark.parametrize("name", NAMES)
def test_python_encode_then_c_unpack(fw, db, name: str) -> None:
    ffi, lib = fw.ffi, fw.lib
    m, rng, proto = db.get_message_by_name(name), random.Random(name), Protocol()
    cfg, rx = cfg_of(fw, db, name), new_rx(fw)
    unpack = getattr(lib, f"{c_name(name)}_unpack")
    for i in range(200):
        values = random_values(m, rng)
        proto.open_cycle(59900 + i if i < 100 else i - 100)   # across the count's wrap
        data = bytes(proto.encode(name, values).data)
        assert c_check(fw, cfg, rx, data, proto.clock.cycle) == \
            (E2EStatus.INITIAL if i == 0 else E2EStatus.OK)
        st = ffi.new(f"struct {c_name(name)}_t *")
        assert unpack(st, data, len(data)) == 0
        raw = m.decode(data, decode_choices=False, scaling=False)
        for s in m.signals:
            assert getattr(st, s.name) == raw[s.name], f"{name}.{s.name} raw"
            if s.name in E2E_SIGNALS or s.name not in values:
                assert s.name != "cycle" or getattr(st, s.name) == proto.clock.cycle
                continue
            phys = getattr(lib, f"{c_name(name)}_{s.name}_decode")(getattr(st, s.name))
            assert phys == pytest.approx(values[s.name], abs=physical_tolerance(s, values[s.name]))


@pytest.mark.parametrize("name", NAMES)
def test_c_pack_then_python_decode(fw, db, name: str) -> None:
    ffi, lib = fw.ffi, fw.lib
    m, rng, proto = db.get_message_by_name(name), random.Random(name + "c"), Protocol()
    cfg, tx = cfg_of(fw, db, name), ffi.new("hdc_e2e_p02_tx_state_t *")
    pack = getattr(lib, f"{c_name(name)}_pack")
    for i in range(200):
        # Two LSB of margin: float32 arithmetic near the range ends must not round past them.
        values = random_values(m, rng, margin_lsb=2)
        st = ffi.new(f"struct {c_name(name)}_t *")
        assert getattr(lib, f"{c_name(name)}_init")(st) == 0
        for s in m.signals:
            if s.name in values:
                encode = getattr(lib, f"{c_name(name)}_{s.name}_encode")
                setattr(st, s.name, encode(values[s.name]))
                py_raw = s.conversion.numeric_scaled_to_raw(values[s.name])
                # C rounds in float32 and half away from zero: at most one LSB apart.
                assert abs(getattr(st, s.name) - py_raw) <= (abs(py_raw) * 1e-6 if s.is_float
                                                             else 1), f"{name}.{s.name}"
        buf = ffi.new("uint8_t[8]")
        assert pack(buf, st, 8) == m.length
        proto.open_cycle(59900 + i if i < 100 else i - 100)   # across the count's wrap
        frame = c_protect(fw, cfg, tx, bytes(ffi.buffer(buf, m.length)), proto.clock.cycle)
        rx = proto.decode(can.Message(arbitration_id=m.frame_id, data=frame,
                                      is_extended_id=False))
        assert rx.status == (E2EStatus.INITIAL if i == 0 else E2EStatus.OK)
        assert rx.counter == (proto.clock.cycle if cfg.cycle_bound else i) % 16
        if "cycle" in rx.signals and cfg.cycle_stamp_byte:
            assert rx.signals["cycle"] == proto.clock.cycle
        for s in m.signals:
            if s.name in values:
                c_phys = getattr(lib, f"{c_name(name)}_{s.name}_decode")(getattr(st, s.name))
                assert rx.signals[s.name] == pytest.approx(c_phys, rel=FLOAT32_EPS, abs=1e-12)
                one_lsb = 0.0 if s.is_float else s.scale / 2  # the rounding may differ by 1
                assert rx.signals[s.name] == pytest.approx(
                    values[s.name], abs=physical_tolerance(s, values[s.name]) + one_lsb)


def test_unpack_and_pack_check_the_buffer_size(fw) -> None:
    ffi, lib = fw.ffi, fw.lib
    st = ffi.new("struct hdc_can_torque_cmd_t *")
    buf = ffi.new("uint8_t[8]")
    assert lib.hdc_can_torque_cmd_pack(buf, st, 7) < 0
    assert lib.hdc_can_torque_cmd_unpack(st, buf, 7) < 0
