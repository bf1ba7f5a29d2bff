"""The control core on a Cortex-M4F (QEMU mps2-an386) gives the native float32 build's bits.

The image (firmware/ports/mps2_an386, built by its port.mk) replays the golden inputs of
hil/experiments/arm_golden.py (the paper task recorded natively in closed loop, plus ticks that take the
hold, NaN/inf, saturation and damped-inverse paths) through five configurations and prints
every output as IEEE bits, with the TORQUE_CMD frame the generated packer and E2E profile 2
make of it. hil.experiments.arm_golden.replay runs the same inputs through the native library. The
expectation is bit identity, not a tolerance: the core avoids libm except sqrtf (correctly
rounded on both), has its own sin/cos, and -ffp-contract=off keeps the M4F's VFMA out, so
both sides execute the same IEEE single-precision operations in the same order.
"""
from __future__ import annotations

import subprocess
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import drivecore
from hil.experiments import arm_golden
from hil.experiments.arm_golden import GoldenInputs, TickOutput

from .qemu_tools import run_image

QEMU_TIMEOUT_S = 120
# link.ld reserves this much stack; the image must fit it on a real part too
RESERVED_STACK_BYTES = 16384


@dataclass
class ImageRun:
    """What the image printed, parsed (see the format in firmware/ports/mps2_an386/main.c)."""

    arm_config_size: int = 0
    native_config_size: int = 0
    layout: dict[int, tuple[int, int]] = field(default_factory=dict)   # leaf -> (arm, native)
    input_hash: int | None = None
    config_leaves: dict[int, dict[int, int]] = field(default_factory=dict)
    ticks: dict[int, list[TickOutput]] = field(default_factory=dict)
    end: tuple[int, int] | None = None
    stack_peak: int | None = None


def parse(text: str) -> ImageRun:
    run = ImageRun()
    n_ints, n_floats = len(arm_golden.OUTPUT_INTS), len(arm_golden.OUTPUT_FLOATS)
    for line in text.splitlines():
        f = line.split()
        if not f or f[0] == "#":
            continue
        tag = f[0]
        if tag == "S":
            run.arm_config_size, run.native_config_size = int(f[1]), int(f[2])
        elif tag == "L":
            run.layout[int(f[1])] = (int(f[2]), int(f[3]))
        elif tag == "H":
            run.input_hash = int(f[1], 16)
        elif tag == "C":
            run.config_leaves.setdefault(int(f[1]), {})[int(f[2])] = int(f[3], 16)
        elif tag == "T":
            c, k = int(f[1]), int(f[2])
            ticks = run.ticks.setdefault(c, [])
            assert k == len(ticks), f"config {c}: tick {k} out of order"
            rest = f[4:]
            assert len(rest) == n_ints + n_floats + 3, f"malformed line: {line}"
            ticks.append(TickOutput(
                status=int(f[3]),
                ints=tuple(int(v, 16) for v in rest[:n_ints]),
                floats=tuple(int(v, 16) for v in rest[n_ints:n_ints + n_floats]),
                frame=bytes.fromhex(rest[-3]), crc=int(rest[-2], 16), check=int(rest[-1])))
        elif tag == "E":
            run.end = (int(f[1]), int(f[2]))
        elif tag == "M":
            run.stack_peak = int(f[1])
    return run


@pytest.fixture(scope="module")
def run(image: Path) -> ImageRun:
    proc = run_image(image, timeout=QEMU_TIMEOUT_S)
    assert proc.returncode == 0, f"the image failed ({proc.returncode}):\n{proc.stdout[-3000:]}"
    return parse(proc.stdout)


@pytest.fixture(scope="module")
def fw() -> drivecore.Firmware:
    return drivecore.load("f32")


@pytest.fixture(scope="module")
def inputs(fw: drivecore.Firmware, run: ImageRun) -> GoldenInputs:
    # recorded again here (deterministic, ~1 s); the hash proves it is the image's sequence
    return arm_golden.record(fw)


@pytest.fixture(scope="module")
def configs(fw: drivecore.Firmware) -> list[tuple[str, Any]]:
    return arm_golden.golden_configs(fw)


@pytest.fixture(scope="module")
def native(fw: drivecore.Firmware, configs: list[tuple[str, Any]], inputs: GoldenInputs
           ) -> dict[int, list[TickOutput]]:
    return {c: arm_golden.replay(fw, cfg, inputs) for c, (_, cfg) in enumerate(configs)}


def ulps(a: int, b: int) -> int:
    """Distance in float32 ulps between two bit patterns (on the monotonic integer line)."""
    def line(u: int) -> int:
        return u if u < 0x80000000 else 0x80000000 - u
    return abs(line(a) - line(b))


def test_the_image_replayed_the_same_inputs_through_every_configuration(
        run: ImageRun, inputs: GoldenInputs, configs: list[tuple[str, Any]]) -> None:
    assert run.end == (len(configs), len(inputs.mode))
    assert run.input_hash == arm_golden.input_hash(inputs)
    assert sorted(run.ticks) == list(range(len(configs)))
    assert all(len(t) == len(inputs.mode) for t in run.ticks.values())


def test_the_field_by_field_configurations_equal_the_native_ones(
        fw: drivecore.Firmware, run: ImageRun, configs: list[tuple[str, Any]]) -> None:
    """The image cannot take the native hdc_config bytes (its enums are one byte: the layout
    line S shows the sizes), so golden.h sets every leaf; here each leaf's value is back."""
    n_leaves = len(arm_golden.config_leaves(fw))
    assert len(run.layout) == n_leaves
    for c, (name, cfg) in enumerate(configs):
        got = [run.config_leaves[c][i] for i in range(n_leaves)]
        want = arm_golden.leaf_values(fw, cfg)
        bad = [(arm_golden.config_leaves(fw)[i].path, g, w)
               for i, (g, w) in enumerate(zip(got, want)) if g != w]
        assert not bad, f"{name}: leaves differ (path, image, native): {bad[:5]}"


def test_every_output_of_every_tick_is_bit_identical_to_the_native_build(
        run: ImageRun, native: dict[int, list[TickOutput]], configs: list[tuple[str, Any]]
        ) -> None:
    names = [f"{s}.{f}[{i}]" for s, f, i in arm_golden.OUTPUT_FLOATS]
    int_names = [f"{s}.{f}" for s, f in arm_golden.OUTPUT_INTS]
    differences: list[str] = []
    compared = 0
    for c, (cfg_name, _) in enumerate(configs):
        for k, (arm, nat) in enumerate(zip(run.ticks[c], native[c])):
            compared += 2 + len(arm.ints) + len(arm.floats) + len(arm.frame) + 1
            where = f"{cfg_name} tick {k}"
            if arm.status != nat.status:
                differences.append(f"{where}: status {arm.status} != {nat.status}")
            for n, a, b in zip(int_names, arm.ints, nat.ints):
                if a != b:
                    differences.append(f"{where}: {n} {a:#x} != {b:#x}")
            for n, a, b in zip(names, arm.floats, nat.floats):
                if a != b:
                    differences.append(f"{where}: {n} {a:08x} != {b:08x} ({ulps(a, b)} ulp)")
            if (arm.frame, arm.crc, arm.check) != (nat.frame, nat.crc, nat.check):
                differences.append(f"{where}: TORQUE_CMD {arm.frame.hex()}/{arm.crc:02x}/"
                                   f"{arm.check} != {nat.frame.hex()}/{nat.crc:02x}/{nat.check}")
    print(f"compared {compared} values (status, integers, float bits, frame bytes, CRC, check)"
          f" over {len(configs)} configurations: {len(differences)} differ")
    assert not differences, f"{len(differences)} differences, first: {differences[:10]}"


def test_the_golden_run_reaches_the_paths_it_is_meant_to_cover(
        fw: drivecore.Firmware, native: dict[int, list[TickOutput]],
        configs: list[tuple[str, Any]], inputs: GoldenInputs) -> None:
    """Bit identity only means something if the ticks did real work: torques, task ticks,
    saturation, rejected inputs, the damped inverse, and a held tick."""
    lib = fw.lib
    i_flags = [f for _, f in arm_golden.OUTPUT_INTS].index("flags")
    i_sat = [f for _, f in arm_golden.OUTPUT_INTS].index("saturated")
    for c, (name, _) in enumerate(configs):
        ticks = native[c]
        flags = [t.ints[i_flags] for t in ticks]
        tau = np.array([t.floats[:2] for t in ticks], dtype=np.uint32).view(np.float32)
        assert np.count_nonzero(tau[:inputs.recorded_ticks]) > inputs.recorded_ticks, name
        assert sum(bool(f & lib.HDC_FLAG_TASK_TICK) for f in flags) >= inputs.recorded_ticks // 10
        assert any(t.status == lib.HDC_E_NOT_FINITE for t in ticks), name
        assert any(f & lib.HDC_FLAG_INPUT_REJECTED for f in flags), name
        assert any(t.ints[i_sat] == 0b11 for t in ticks), name
        assert any(f & lib.HDC_FLAG_SINGULARITY_DAMPED for f in flags), name
        assert len({t.frame[0] for t in ticks}) > 100, f"{name}: E2E CRCs barely vary"
    assert arm_golden.MODE_HOLD in set(inputs.mode.tolist())


def test_the_comparison_sees_a_one_ulp_change_in_one_gain(
        fw: drivecore.Firmware, run: ImageRun, configs: list[tuple[str, Any]],
        inputs: GoldenInputs) -> None:
    """The check is sharp: nudging K_v1 by one ulp natively is visible against the image."""
    cfg = fw.ffi.new("hdc_config *", configs[0][1][0])
    kv1 = np.float32(cfg.velocity.kv1)
    cfg.velocity.kv1 = float(np.nextafter(kv1, np.float32(np.inf)))
    nudged = arm_golden.replay(fw, cfg, inputs)
    assert any(a.floats != b.floats for a, b in zip(run.ticks[0], nudged))


def test_the_image_fits_the_stack_its_linker_script_reserves(run: ImageRun) -> None:
    assert run.stack_peak is not None and 0 < run.stack_peak < RESERVED_STACK_BYTES
