"""Golden inputs for the Cortex-M4F equivalence image (firmware/ports/mps2_an386).

`python -m hil.experiments.arm_golden --out build/mps2_an386/golden.h` records the paper's Section 5 task in
closed loop (the float32 core natively, hdc_controller_step, against hil.plant.contact_plant) and
writes, as a C header for the image:
- the measurement and set-point sequence the core saw, every value as its float32 bits, plus
  a few appended ticks that take the other paths (a held tick, NaN/inf inputs, saturation, a
  near-singular pose);
- five configurations (the paper's; joint_rate_mapping; the full nominal model; both; Fig. 9's
  continuous laws), written as one field assignment per leaf field, because the arm-none-eabi
  ABI packs enums in one byte (-fshort-enums is its default) so the native hdc_config bytes
  do not fit the target's struct;
- the list of per-tick outputs the image prints, as C expressions, so that the image and
  `replay()` below (the same inputs through the native library) print the same values.

tests/arm/test_qemu_equivalence.py runs the image in QEMU and compares its lines with
`replay()` bit for bit.
"""
from __future__ import annotations

import argparse
import math
import struct
import sys
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

import drivecore

from hil.bench.firmware_config import firmware_config
from hil.plant.contact_plant import ContactPlant
from hil.experiments.paper import VARIANTS
from hil.scenario import Scenario, load_scenario

# Per tick: q[2], qd[2], force[2] (base frame), set-point force[2], velocity[2] (task frame)
INPUT_WORDS = 10
MODE_STEP, MODE_HOLD = 0, 1
CONFIG_NAMES = ("paper", "joint_rate_mapping", "nominal_full", "mapping_and_full", "continuous")

# What the image prints after every tick, in this order, as float32 bits: (struct, field,
# index) read from the command or the controller. Integers are printed separately.
OUTPUT_FLOATS: tuple[tuple[str, str, int], ...] = (
    ("cmd", "tau", 0), ("cmd", "tau", 1),
    ("ctl", "sigma", 0), ("ctl", "sigma", 1),
    ("ctl", "u0", 0), ("ctl", "u0", 1),
    ("ctl", "qd_desired", 0), ("ctl", "qd_desired", 1),
    ("ctl", "qdd_desired", 0), ("ctl", "qdd_desired", 1),
    ("ctl", "a_task", 0), ("ctl", "a_task", 1),
    ("ctl", "a_desired", 0), ("ctl", "a_desired", 1),
    ("ctl", "f_desired_base", 0), ("ctl", "f_desired_base", 1),
    ("ctl", "v_task", 0), ("ctl", "f_task", 1),
    ("ctl", "velocity_error", 0), ("ctl", "force_error", 1),
)
OUTPUT_INTS: tuple[tuple[str, str], ...] = (
    ("cmd", "flags"), ("cmd", "saturated"), ("ctl", "joint_ticks"), ("ctl", "task_ticks"),
    ("ctl", "pending_ticks"), ("ctl", "pending"), ("ctl", "flags_seen"),
)
TORQUE_CMD_LENGTH = 8


@dataclass(frozen=True)
class Leaf:
    """One scalar field of hdc_config, as cffi (the native build) sees it."""

    path: str     # C member designator, e.g. "sliding.rho[1]"
    kind: str     # "float", "int" or "enum"
    cname: str    # C type name
    offset: int   # native offset, bytes
    size: int


@dataclass(frozen=True)
class GoldenInputs:
    words: np.ndarray            # (n, INPUT_WORDS) uint32, float32 bits
    mode: np.ndarray             # (n,) uint8, MODE_STEP or MODE_HOLD
    recorded_ticks: int          # ticks 0 .. recorded_ticks-1 are the closed-loop recording
    closed_loop_tau: np.ndarray  # (recorded_ticks, 2) float32 bits the recording commanded


@dataclass(frozen=True)
class TickOutput:
    """What one tick prints: the status, the integers, the floats' bits, the torque frame."""

    status: int
    ints: tuple[int, ...]
    floats: tuple[int, ...]
    frame: bytes
    crc: int
    check: int


def config_leaves(fw: drivecore.Firmware) -> list[Leaf]:
    """Every scalar field of hdc_config, depth first in declaration order."""
    ffi = fw.ffi

    def walk(t: Any, path: str, off: int) -> Iterator[Leaf]:
        if t.kind == "struct":
            for name, f in t.fields:
                yield from walk(f.type, f"{path}.{name}" if path else name, off + f.offset)
        elif t.kind == "array":
            for i in range(t.length):
                yield from walk(t.item, f"{path}[{i}]", off + i * ffi.sizeof(t.item))
        elif t.kind == "enum":
            yield Leaf(path, "enum", t.cname, off, ffi.sizeof(t))
        elif t.kind == "primitive":
            kind = "float" if t.cname in ("float", "double") else "int"
            yield Leaf(path, kind, t.cname, off, ffi.sizeof(t))
        else:
            raise TypeError(f"hdc_config.{path}: no golden encoding for a {t.kind}")

    return list(walk(ffi.typeof("hdc_config"), "", 0))


def leaf_values(fw: drivecore.Firmware, cfg: Any) -> list[int]:
    """Each leaf's value as the image prints it: float bits, or the integer value."""
    raw = bytes(fw.ffi.buffer(cfg))
    out = []
    for leaf in config_leaves(fw):
        chunk = raw[leaf.offset:leaf.offset + leaf.size]
        if leaf.kind == "float":
            if leaf.size != 4:
                raise TypeError("the golden image is float32: build drivecore f32")
            out.append(struct.unpack("<I", chunk)[0])
        else:
            signed = leaf.kind == "enum" or leaf.cname.startswith("int")
            out.append(int.from_bytes(chunk, "little", signed=signed) & 0xFFFFFFFF)
    return out


def golden_configs(fw: drivecore.Firmware, scenario: Scenario | None = None
                   ) -> list[tuple[str, Any]]:
    """The configurations of CONFIG_NAMES, each validated by the firmware: the paper's, with
    joint_rate_mapping, with the full nominal model, with both, and Fig. 9's continuous laws
    (Tr = 5 ms)."""
    sc = scenario or load_scenario()
    lib = fw.lib
    paper = firmware_config(fw, sc, VARIANTS[0])
    mapping = firmware_config(fw, sc, VARIANTS[0])
    mapping.joint_rate_mapping = True
    full = firmware_config(fw, sc, VARIANTS[0])
    full.nominal = lib.HDC_NOMINAL_FULL
    both = firmware_config(fw, sc, VARIANTS[0])
    both.joint_rate_mapping = True
    both.nominal = lib.HDC_NOMINAL_FULL
    continuous = firmware_config(fw, sc, VARIANTS[1])
    configs = list(zip(CONFIG_NAMES, (paper, mapping, full, both, continuous)))
    for name, cfg in configs:
        st = lib.hdc_config_validate(cfg)
        if st != lib.HDC_OK:
            raise ValueError(f"golden configuration {name} is invalid: "
                             + fw.ffi.string(lib.hdc_status_name(st)).decode())
    return configs


def _bits(x: float) -> int:
    return int(np.float32(x).view(np.uint32))


def _f32(bits: int) -> float:
    return float(np.uint32(bits).view(np.float32))


def _set_inputs(row: np.ndarray, meas: Any, sp: Any) -> None:
    vals = [_f32(int(w)) for w in row]
    meas.q[0], meas.q[1], meas.qd[0], meas.qd[1], meas.force[0], meas.force[1] = vals[:6]
    sp.force[0], sp.force[1], sp.velocity[0], sp.velocity[1] = vals[6:]


def record(fw: drivecore.Firmware, scenario: Scenario | None = None,
           ticks: int | None = None) -> GoldenInputs:
    """The paper task in closed loop (the default: its whole duration), then the extra ticks.

    Like the bench: the force frame and the set-points arrive on task ticks and are held in
    between (the drive keeps the last ones), the joint measurements every tick."""
    sc = scenario or load_scenario()
    ffi, lib = fw.ffi, fw.lib
    cfg = golden_configs(fw, sc)[0][1]
    tj = sc.controller.joint_period
    ratio = sc.controller.joint_ratio
    n = int(round(sc.task.duration / tj)) if ticks is None else ticks
    sign = 1.0 if sc.task.direction == "ccw" else -1.0
    normal = lib.HDC_TASK_AXIS_NORMAL
    plant = ContactPlant.from_scenario(sc)
    ctl = ffi.new("hdc_controller *")
    meas = ffi.new("hdc_measurement *")
    sp = ffi.new("hdc_setpoint *")
    cmd = ffi.new("hdc_command *")
    rows: list[list[int]] = []
    taus: list[list[int]] = []
    held = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]   # force[2], sp force[2], sp velocity[2]
    for k in range(n):
        m = plant.measure()
        if k % ratio == 0:
            t_task = k * tj
            f_d = sc.task.force_desired_at(t_task)
            v_d = sign * sc.task.velocity_desired_at(t_task)
            spf = [f_d if i == normal else 0.0 for i in range(2)]
            spv = [0.0 if i == normal else v_d for i in range(2)]
            held = [float(m.force[0]), float(m.force[1]), *spf, *spv]
        row = [_bits(float(m.q[0])), _bits(float(m.q[1])), _bits(float(m.qdot[0])),
               _bits(float(m.qdot[1]))] + [_bits(v) for v in held]
        rows.append(row)
        _set_inputs(np.asarray(row, dtype=np.uint32), meas, sp)
        if k == 0:
            st = lib.hdc_controller_init(ctl, cfg, meas)
            if st != lib.HDC_OK:
                raise RuntimeError("hdc_controller_init: "
                                   + ffi.string(lib.hdc_status_name(st)).decode())
        if lib.hdc_controller_step(ctl, meas, sp, cmd) != lib.HDC_OK:
            raise RuntimeError(f"the recording run rejected its own input at tick {k}")
        taus.append([_bits(cmd.tau[0]), _bits(cmd.tau[1])])
        plant.step((float(cmd.tau[0]), float(cmd.tau[1])), tj)
    modes = [MODE_STEP] * n
    extra_rows, extra_modes = _extra_ticks(rows[-1], n, ratio)
    words = np.asarray(rows + extra_rows, dtype=np.uint32)
    return GoldenInputs(words=words, mode=np.asarray(modes + extra_modes, dtype=np.uint8),
                        recorded_ticks=n, closed_loop_tau=np.asarray(taus, dtype=np.uint32))


def _extra_ticks(last: list[int], first: int, ratio: int) -> tuple[list[list[int]], list[int]]:
    """Ticks after the recording that exercise the other paths, open loop: a held tick on a
    task tick, NaN and inf inputs (rejected, zero torque), a joint speed at a task tick that
    saturates the torques, and a task tick at an almost stretched arm (the damped inverse of
    eq. (9)); five task periods in all."""
    nan, inf = float("nan"), float("inf")
    base = [_f32(w) for w in last]
    rows: list[list[float]] = []
    modes: list[int] = []
    joint_tick = first   # the controller's count: a rejected input does not advance it

    def add(values: Sequence[float], mode: int = MODE_STEP) -> None:
        nonlocal joint_tick
        rows.append(list(values))
        modes.append(mode)
        if mode == MODE_HOLD or all(math.isfinite(v) for v in values):
            joint_tick += 1

    def until_task_tick(values: Sequence[float]) -> None:
        while joint_tick % ratio != 0:
            add(values)

    if first % ratio != 0:
        raise ValueError("the extra ticks expect the recording to end on a task tick boundary")
    add(base, MODE_HOLD)                                    # a lost frame where a task tick falls
    add([nan, *base[1:]])                                   # NaN joint angle
    add([*base[:5], inf, *base[6:]])                        # inf force
    add([*base[:8], nan, base[9]])                          # NaN set-point velocity
    until_task_tick(base)
    # a joint speed far off at a task tick: the huge task acceleration it asks for saturates
    # both torques once it is active (after the delay Tr)
    add([base[0], base[1], 40.0, -40.0, *base[4:]])
    until_task_tick(base)
    add(base)
    until_task_tick(base)
    stretched = [0.3, -1.0e-3, 0.0, 0.0, *base[4:]]         # |det J| tiny at this task tick
    add(stretched)
    until_task_tick(stretched)
    add(base)
    until_task_tick(base)
    return [[_bits(v) for v in r] for r in rows], modes


def input_hash(inputs: GoldenInputs) -> int:
    """FNV-1a (32 bit) over the mode byte and the input words of every tick, as the image
    computes it: proves both sides replay the same sequence."""
    h = 0x811C9DC5
    for k in range(len(inputs.mode)):
        data = bytes([int(inputs.mode[k])]) + struct.pack("<" + "I" * INPUT_WORDS,
                                                          *map(int, inputs.words[k]))
        for b in data:
            h = ((h ^ b) * 0x01000193) & 0xFFFFFFFF
    return h


def replay(fw: drivecore.Firmware, cfg: Any, inputs: GoldenInputs) -> list[TickOutput]:
    """The golden inputs through the native library, producing what the image prints."""
    ffi, lib = fw.ffi, fw.lib
    ctl = ffi.new("hdc_controller *")
    meas = ffi.new("hdc_measurement *")
    sp = ffi.new("hdc_setpoint *")
    cmd = ffi.new("hdc_command *")
    msg = ffi.new("struct hdc_can_torque_cmd_t *")
    data = ffi.new("uint8_t[]", TORQUE_CMD_LENGTH)
    tx = ffi.new("hdc_e2e_p02_tx_state_t *")
    rx = ffi.new("hdc_e2e_p02_rx_state_t *")
    e2e = lib.hdc_can_e2e_config(lib.HDC_CAN_ID_TORQUE_CMD)
    lib.hdc_e2e_p02_tx_init(tx)
    lib.hdc_e2e_p02_rx_init(rx)
    _set_inputs(inputs.words[0], meas, sp)
    st = lib.hdc_controller_init(ctl, cfg, meas)
    if st != lib.HDC_OK:
        raise RuntimeError("hdc_controller_init: " + ffi.string(lib.hdc_status_name(st)).decode())
    src = {"ctl": ctl, "cmd": cmd}
    out = []
    for k in range(len(inputs.mode)):
        _set_inputs(inputs.words[k], meas, sp)
        if inputs.mode[k] == MODE_HOLD:
            st = lib.hdc_controller_hold(ctl, cmd)
        else:
            st = lib.hdc_controller_step(ctl, meas, sp, cmd)
        lib.hdc_can_torque_cmd_init(msg)
        msg.drive_state = lib.HDC_DRIVE_RUNNING
        msg.cycle = k % 60000
        msg.tau1 = lib.hdc_can_torque_cmd_tau1_encode(cmd.tau[0])
        msg.tau2 = lib.hdc_can_torque_cmd_tau2_encode(cmd.tau[1])
        if lib.hdc_can_torque_cmd_pack(data, msg, TORQUE_CMD_LENGTH) != TORQUE_CMD_LENGTH:
            raise RuntimeError("hdc_can_torque_cmd_pack failed")
        if lib.hdc_e2e_p02_protect(e2e, tx, data, TORQUE_CMD_LENGTH) != lib.HDC_E2E_OK:
            raise RuntimeError("hdc_e2e_p02_protect failed")
        crc = lib.hdc_e2e_crc8h2f(data, TORQUE_CMD_LENGTH, 0xFF, True)
        check = lib.hdc_e2e_p02_check(e2e, rx, data, TORQUE_CMD_LENGTH)
        ints = tuple(int(getattr(src[s], f)) & 0xFFFFFFFF for s, f in OUTPUT_INTS)
        floats = tuple(_bits(getattr(src[s], f)[i]) for s, f, i in OUTPUT_FLOATS)
        out.append(TickOutput(int(st), ints, floats, bytes(ffi.buffer(data)), int(crc),
                              int(check)))
    return out


def _c_float(bits: int) -> str:
    v = _f32(bits)
    if not math.isfinite(v):
        raise ValueError("a configuration value is not finite")
    return f"{v.hex()}f /* {v!r} */"


def header_text(fw: drivecore.Firmware, configs: list[tuple[str, Any]],
                inputs: GoldenInputs) -> str:
    leaves = config_leaves(fw)
    lines = [
        "/* Generated by `python -m hil.experiments.arm_golden`: do not edit. Golden inputs of the",
        " * mps2-an386 equivalence image (firmware/ports/mps2_an386/main.c), recorded from the",
        " * paper task with the native float32 core. */",
        "#ifndef HDC_GOLDEN_H",
        "#define HDC_GOLDEN_H",
        "",
        "#include <stdbool.h>",
        "#include <stddef.h>",
        "#include <stdint.h>",
        "#include <string.h>",
        "",
        '#include "hdc/controller.h"',
        "",
        f"#define HDC_GOLDEN_TICKS {len(inputs.mode)}U",
        f"#define HDC_GOLDEN_RECORDED_TICKS {inputs.recorded_ticks}U",
        f"#define HDC_GOLDEN_INPUT_WORDS {INPUT_WORDS}U",
        f"#define HDC_GOLDEN_INPUT_HASH 0x{input_hash(inputs):08x}UL",
        f"#define HDC_GOLDEN_CONFIGS {len(configs)}U",
        f"#define HDC_GOLDEN_CONFIG_LEAVES {len(leaves)}U",
        f"#define HDC_GOLDEN_NATIVE_CONFIG_SIZE {fw.ffi.sizeof('hdc_config')}U",
        f"#define HDC_GOLDEN_MODE_HOLD {MODE_HOLD}U",
        f"#define HDC_GOLDEN_OUTPUT_FLOATS {len(OUTPUT_FLOATS)}U",
        f"#define HDC_GOLDEN_OUTPUT_INTS {len(OUTPUT_INTS)}U",
        "",
        "/* The per-tick outputs, in the order the test expects them */",
        "#define HDC_GOLDEN_FLOAT_OUTPUTS(ctl, cmd) { "
        + ", ".join(f"({s})->{f}[{i}]" for s, f, i in OUTPUT_FLOATS) + " }",
        "#define HDC_GOLDEN_INT_OUTPUTS(ctl, cmd) { "
        + ", ".join(f"(uint32_t)({s})->{f}" for s, f in OUTPUT_INTS) + " }",
        "",
        "/* Per tick: 0 = hdc_controller_step, 1 = hdc_controller_hold (a lost measurement) */",
        "static const uint8_t hdc_golden_mode[HDC_GOLDEN_TICKS] = {",
    ]
    modes = [str(int(m)) for m in inputs.mode]
    lines += ["    " + ", ".join(modes[i:i + 32]) + "," for i in range(0, len(modes), 32)]
    lines += [
        "};",
        "",
        "/* Per tick, float32 bits: q[2], qd[2], force[2] (base frame), set-point force[2],",
        " * velocity[2] (task frame). Bits rather than literals: NaN and inf are inputs too. */",
        "static const uint32_t hdc_golden_input[HDC_GOLDEN_TICKS][HDC_GOLDEN_INPUT_WORDS] = {",
    ]
    for k, row in enumerate(inputs.words):
        lines.append("    { " + ", ".join(f"0x{int(w):08x}UL" for w in row) + f" }}, /* {k} */")
    lines += ["};", "", "/* Native offsets of the leaves of hdc_config (x86-64 cffi build) */",
              "static const uint16_t hdc_golden_native_offset[HDC_GOLDEN_CONFIG_LEAVES] = {"]
    lines += [f"    {leaf.offset}, /* {leaf.path} */" for leaf in leaves]
    lines += ["};", "", "/* The same leaves in this build */",
              "static const uint16_t hdc_golden_offset[HDC_GOLDEN_CONFIG_LEAVES] = {"]
    lines += [f"    (uint16_t)offsetof(hdc_config, {leaf.path})," for leaf in leaves]
    lines += ["};", "",
              "/* Leaf i of a configuration as the image prints it: float bits or the value */",
              "static uint32_t hdc_golden_float_bits(float v)",
              "{",
              "    uint32_t u;",
              "    memcpy(&u, &v, sizeof u);",
              "    return u;",
              "}",
              "",
              "static uint32_t hdc_golden_config_leaf(const hdc_config *c, unsigned i)",
              "{",
              "    switch (i) {"]
    for i, leaf in enumerate(leaves):
        if leaf.kind == "float":
            expr = f"hdc_golden_float_bits(c->{leaf.path})"
        else:
            expr = f"(uint32_t)c->{leaf.path}"
        lines.append(f"    case {i}U: return {expr};")
    lines += ["    default: return 0xFFFFFFFFUL;", "    }", "}", ""]
    lines.append("/* The configurations, field by field (the native bytes do not fit this ABI) */")
    for (name, cfg) in configs:
        values = leaf_values(fw, cfg)
        lines.append(f"static void hdc_golden_config_{name}(hdc_config *c)")
        lines.append("{")
        lines.append("    memset(c, 0, sizeof *c);")
        for leaf, v in zip(leaves, values):
            if leaf.kind == "float":
                rhs = _c_float(v)
            elif leaf.kind == "enum":
                signed = v - (1 << 32) if v & 0x80000000 else v
                rhs = f"({leaf.cname}){signed}"
            elif leaf.cname == "_Bool":
                rhs = "true" if v else "false"
            else:
                rhs = f"({leaf.cname}){v}U"
            lines.append(f"    c->{leaf.path} = {rhs};")
        lines.append("}")
        lines.append("")
    lines.append("static const char *const hdc_golden_config_name[HDC_GOLDEN_CONFIGS] = {")
    lines += [f'    "{name}",' for name, _ in configs]
    lines += ["};", "",
              "static void (*const hdc_golden_config_set[HDC_GOLDEN_CONFIGS])(hdc_config *c) = {"]
    lines += [f"    hdc_golden_config_{name}," for name, _ in configs]
    lines += ["};", "", "#endif", ""]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, required=True, help="the header to write")
    ap.add_argument("--ticks", type=int, default=None,
                    help="closed-loop joint ticks to record (default: the whole task)")
    args = ap.parse_args(argv)
    fw = drivecore.load("f32")
    inputs = record(fw, ticks=args.ticks)
    configs = golden_configs(fw)
    # the open-loop replay of the recording must be the recording itself
    got = replay(fw, configs[0][1], inputs)[:inputs.recorded_ticks]
    if [g.floats[:2] for g in got] != [tuple(map(int, t)) for t in inputs.closed_loop_tau]:
        print("replaying the recording natively does not give its torques", file=sys.stderr)
        return 1
    args.out.parent.mkdir(parents=True, exist_ok=True)
    text = header_text(fw, configs, inputs)
    tmp = args.out.with_suffix(".tmp")
    tmp.write_text(text)
    tmp.replace(args.out)
    print(f"{args.out}: {len(inputs.mode)} ticks ({inputs.recorded_ticks} recorded), "
          f"{len(configs)} configurations, input hash 0x{input_hash(inputs):08x}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
