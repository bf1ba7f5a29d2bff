#!/usr/bin/env python3
"""Writes the committed seed corpora, firmware/fuzz/corpus/<harness>/<scenario>: valid
sequences in each harness's input format (the comment at the top of each fuzz_*.c), one per
scenario a campaign should start from: every start state running the task, arming and
starting, the stop and its clear, live writes, saves and power cuts, a trace capture.

    python3 firmware/fuzz/make_seeds.py [--out DIR]      (standard library only)

The fuzzer takes it from there; `make fuzz-merge` adds what a run found that covers more.
Byte codes here mirror the harnesses' enums; tests/fuzz replays every seed through its
harness, so a seed the format no longer fits is a failing test, not a silent one.
"""
from __future__ import annotations

import argparse
import re
import struct
import zlib
from pathlib import Path

HERE = Path(__file__).resolve().parent
CORPUS = HERE / "corpus"
PARAMS_H = HERE.parents[0] / "drive" / "generated" / "hdc_params.h"

# fuzz_start (drive_bench.h)
BOOT, IDLE, IDLE_STREAMS, ARMED, START_PENDING, RUNNING, FAULT, ESTOP, STORE_FAULT, MASTER, \
    NO_STORE = range(11)
START_NAMES = ("boot", "idle", "idle_streams", "armed", "start_pending", "running", "fault",
               "estop", "store_fault", "master", "no_store")
# DRIVE_COMMAND.command, PARAM_REQUEST.op
DISARM, ARM, START, CLEAR = range(4)
READ, WRITE, SAVE, RESTORE = range(4)
# index in the drive harness's DBC_IDS (the received ones first)
ID_ESTOP, ID_COMMAND, ID_SYNC, ID_JOINT1, ID_JOINT2, ID_FORCE, ID_SETPOINT, ID_PARAM, \
    ID_TRACE_CONFIG, ID_TRACE_TRIGGER, ID_TRACE_READ, ID_TORQUE = range(12)


def param_index() -> dict[str, int]:
    """Parameter name -> position in the generated table (hdc_param_info_at), which is sorted
    by id like the enum in hdc_params.h."""
    block = re.search(r"typedef enum \{([^}]*)\} hdc_param_id;", PARAMS_H.read_text())
    if block is None:
        raise SystemExit(f"no hdc_param_id enum in {PARAMS_H}")
    names = re.findall(r"HDC_PARAM_([A-Z0-9_]+) = \d+", block.group(1))
    return {n.lower(): i for i, n in enumerate(names)}


PARAM = param_index()


def u16(v: int) -> bytes:
    return struct.pack("<H", v & 0xFFFF)


def u32(v: int) -> bytes:
    return struct.pack("<I", v & 0xFFFFFFFF)


def f32(v: float) -> bytes:
    return struct.pack("<f", v)


# --- values as param_choice.h reads them ------------------------------------------------
def value_min() -> bytes:
    return bytes([0])


def value_max() -> bytes:
    return bytes([1])


def value_default() -> bytes:
    return bytes([2])


def value_between(fraction: float) -> bytes:
    return bytes([3]) + u16(round(fraction * 65535))


def value_raw(v: float) -> bytes:
    return bytes([0xE0]) + f32(v)


def pid(name: str) -> bytes:
    return bytes([PARAM[name]])


# --- drive_rx operations (fuzz_drive_rx.c) ----------------------------------------------
def cycles(n: int, flags: int = 0, lost: int = 1) -> bytes:
    out = b""
    while n > 0:
        k = min(n, 16)
        out += bytes([2 | (k - 1) << 4, flags, lost - 1])
        n -= k
    return out


def timeouts(n: int) -> bytes:
    return bytes([3 | (n - 1) << 4])


def command(cmd: int, variant: int = 0, extra: bytes = b"") -> bytes:
    return bytes([4 | (cmd | variant << 2) << 4]) + extra


def param(op: int, name: str, value: bytes = b"\x02") -> bytes:
    return bytes([5 | op << 4]) + pid(name) + value


def protected(id_index: int, data: bytes, arg: int = 0, dlc_sel: int = 0) -> bytes:
    return bytes([1 | arg << 4, dlc_sel, id_index]) + data.ljust(8, b"\0")


def raw(id_sel: int, dlc: int, data: bytes, raw_id: bytes = b"") -> bytes:
    """id_sel < 0xF0: the DBC's ID at that index; 0xF0..0xFE: an 11-bit raw_id (u16);
    0xFF: any 32-bit raw_id."""
    return bytes([0, id_sel]) + raw_id + bytes([dlc]) + data.ljust(8, b"\0")


def trace_config(channels: int, signals: tuple[int, int, int, int], decimation: int) -> bytes:
    return bytes([6 | 0 << 4, channels, *signals]) + u16(decimation)


def trace_trigger(mode: int, source: int, pretrigger: int, level: float) -> bytes:
    return bytes([6 | 1 << 4, mode, source, pretrigger]) + f32(level)


def trace_read(start: int, count: int) -> bytes:
    return bytes([6 | 2 << 4]) + u16(start) + bytes([count])


def trace_op(sub: int) -> bytes:
    return bytes([6 | sub << 4])


def replay(back: int, flip_bit: int | None = None) -> bytes:
    if flip_bit is None:
        return bytes([7, back])
    return bytes([7 | 1 << 4, back, flip_bit])


def boot(tick_ns: int = 250_000) -> bytes:
    return bytes([8]) + u32(tick_ns)


def reboot(flip_at: int | None = None, bit: int = 0) -> bytes:
    if flip_at is None:
        return bytes([9])
    return bytes([9 | (1 | bit << 1) << 4]) + u16(flip_at)


def plant_joints(q1: int, v1: int, q2: int, v2: int) -> bytes:
    return bytes([10 | 0 << 4]) + b"".join(u32(v) for v in (q1, v1, q2, v2))


def plant_force(fx: int, fy: int) -> bytes:
    return bytes([10 | 1 << 4]) + u32(fx) + u32(fy)


def plant_setpoint(f_d: int, v_d: int) -> bytes:
    return bytes([10 | 2 << 4]) + u16(f_d) + u16(v_d)


def plant_nominal() -> bytes:
    return bytes([10 | 3 << 4])


SHUTDOWN = bytes([11])


def drive_seeds() -> dict[str, bytes]:
    s: dict[str, bytes] = {}
    for start, name in enumerate(START_NAMES):
        s[f"{name}_cycles"] = bytes([start]) + cycles(24)
    s["idle_arm_start_run"] = bytes([IDLE]) + cycles(3, 0x04) + command(ARM) + command(START) \
        + cycles(30)
    s["running_disarm_rearm"] = bytes([RUNNING]) + cycles(3) + command(DISARM) + cycles(2) \
        + command(ARM) + command(START) + cycles(12)
    s["running_stale_disarm"] = bytes([RUNNING]) + cycles(2) + command(DISARM, variant=1) + cycles(3)
    s["armed_replayed_arm"] = bytes([ARMED]) + command(DISARM) + command(ARM, variant=1) + cycles(12)
    s["running_estop_clear_restart"] = bytes([RUNNING]) + cycles(2) \
        + protected(ID_ESTOP, b"\0\0\x01") + cycles(3) + command(CLEAR) + cycles(3) \
        + command(ARM) + command(START) + cycles(12)
    s["running_bad_estop"] = bytes([RUNNING]) + raw(0, 3, b"\x55\x01\x02") + cycles(4)
    s["running_live_tau_max"] = bytes([RUNNING]) + param(WRITE, "tau_max1", value_between(0.02)) \
        + param(WRITE, "tau_max2", value_min()) + cycles(20)
    s["running_locked_write"] = bytes([RUNNING]) + param(WRITE, "joint_ratio", value_raw(5.0)) \
        + param(SAVE, "ts") + param(RESTORE, "ts") + cycles(4)
    s["idle_writes_save_reboot"] = bytes([IDLE]) + param(WRITE, "k_star", value_between(0.3)) \
        + param(WRITE, "rho1", value_max()) + param(SAVE, "ts") + reboot() + cycles(3) \
        + param(READ, "store_state")
    s["idle_restore_defaults"] = bytes([IDLE]) + param(WRITE, "law", value_max()) \
        + param(RESTORE, "ts") + param(READ, "law")
    s["store_fault_clear_arm"] = bytes([STORE_FAULT]) + command(CLEAR) + cycles(3) + command(ARM) \
        + command(START) + cycles(12)
    s["running_trace_capture"] = bytes([RUNNING]) + trace_config(2, (2, 3, 0, 0), 1) \
        + trace_trigger(0, 2, 10, 0.0) + cycles(48) + trace_op(3) + trace_read(0, 8) \
        + trace_read(8, 8) + trace_op(4)
    s["running_trace_fault_trigger"] = bytes([RUNNING]) + trace_config(1, (26, 0, 0, 0), 2) \
        + trace_trigger(4, 26, 50, 0.0) + cycles(4, 0x03) + trace_op(5) + bytes([1]) \
        + trace_read(0, 4)
    s["running_trace_complete"] = bytes([RUNNING]) + trace_config(4, (0, 2, 6, 8), 1) \
        + trace_trigger(0, 2, 0, 0.0) + cycles(1030) + trace_read(0, 8) + trace_read(1020, 8) \
        + trace_read(2000, 2)
    s["running_lost_syncs"] = bytes([RUNNING]) + cycles(2, 0x20, 3) + cycles(2, 0x40) + cycles(2)
    s["running_missing_joint"] = bytes([RUNNING]) + cycles(2, 0x01) + cycles(3) + cycles(5, 0x02)
    s["running_no_setpoint"] = bytes([RUNNING]) + cycles(60, 0x10)
    s["running_no_force"] = bytes([RUNNING]) + cycles(30, 0x08)
    s["running_sync_timeouts"] = bytes([RUNNING]) + timeouts(4) + cycles(1) + timeouts(8) + cycles(2)
    s["idle_heartbeat"] = bytes([IDLE]) + timeouts(16) * 7
    s["running_replays"] = bytes([RUNNING]) + cycles(2) + replay(0) + replay(2) + replay(3, 9) \
        + cycles(2)
    s["running_fast_plant"] = bytes([RUNNING]) + plant_joints(1_488_682, 8_000_000, -1_896_526,
                                                              -8_000_000) + cycles(6) \
        + plant_nominal() + cycles(2)
    s["running_hard_contact"] = bytes([RUNNING]) + plant_force(0, 8_000_000) \
        + plant_setpoint(30000, -30000) + cycles(22)
    s["running_protected_frames"] = bytes([RUNNING]) + protected(ID_JOINT1, b"", arg=5) \
        + protected(ID_SYNC, b"", arg=3) + protected(ID_SETPOINT, b"\0\x20", arg=4) \
        + protected(ID_COMMAND, b"", dlc_sel=0x13) + cycles(3)
    s["idle_raw_frames"] = bytes([IDLE]) + b"".join(raw(i, 8, bytes(range(i, i + 8)))
                                                   for i in range(16)) \
        + raw(0xF5, 8, b"", u16(0x7FF)) + raw(0xFF, 8, b"", u32(0x18FF0001)) \
        + raw(ID_SYNC, 12, bytes(8)) + raw(ID_TRACE_READ, 3, bytes(3))
    s["boot_estop_boot"] = bytes([BOOT]) + cycles(1) + protected(ID_ESTOP, b"") + boot() \
        + command(CLEAR) + cycles(2)
    s["running_shutdown"] = bytes([RUNNING]) + cycles(2) + SHUTDOWN
    s["idle_corrupt_store_reboot"] = bytes([IDLE]) + param(SAVE, "ts") + reboot(20, 3) \
        + param(READ, "store_state") + command(CLEAR) + reboot()
    s["master_arm_start"] = bytes([MASTER]) + cycles(12) + command(DISARM) + command(ARM) \
        + command(START) + cycles(12)
    s["no_store_save"] = bytes([NO_STORE]) + param(SAVE, "ts") + param(READ, "store_state")
    s["running_far_command"] = bytes([RUNNING]) + command(DISARM, 2, u16(40)) + command(ARM, 3, b"\x07")
    s["idle_not_a_command"] = bytes([IDLE]) + command(ARM, 3, b"\x07") + boot()
    s["running_corrupt_joint_stream"] = bytes([RUNNING]) + b"".join(
        raw(ID_JOINT1, 8, bytes([k] * 8)) + cycles(1) for k in range(5))
    s["running_corrupt_sync_stream"] = bytes([RUNNING]) + b"".join(
        raw(ID_SYNC, 4, bytes([k, 1, 2, 3])) + raw(ID_FORCE, 8, bytes([k] * 8))
        + raw(ID_SETPOINT, 8, bytes([k] * 8)) + cycles(1) for k in range(6))
    s["running_rounded_tau_max"] = bytes([RUNNING]) + param(WRITE, "tau_max1", value_raw(3.01)) \
        + param(WRITE, "tau_max2", value_raw(3.01)) \
        + plant_joints(1_000_000, -8_000_000, -1_000_000, 8_000_000) + cycles(4) \
        + plant_joints(1_000_000, 8_000_000, -1_000_000, -8_000_000) + cycles(4)
    s["running_force_before_lost_syncs"] = bytes([RUNNING]) + cycles(3, 0x24, 2) + cycles(2, 0x20, 6)
    s["start_expires"] = bytes([IDLE]) + param(WRITE, "start_timeout", value_raw(5.0)) + cycles(3) \
        + command(ARM) + command(START) + cycles(8, 0x10)
    s["start_expires_waiting"] = bytes([START_PENDING]) + param(WRITE, "start_timeout", value_raw(3.0)) \
        + cycles(2, 0x20, 4) + cycles(6)
    s["new_cycle_master"] = bytes([RUNNING]) + timeouts(2) \
        + cycles(1) + timeouts(6) + cycles(1, 0x40) + cycles(2)
    s["wrong_force_axes"] = bytes([RUNNING]) + protected(ID_SETPOINT, b"\0\x10") + cycles(2)
    s["trace_refusals"] = bytes([IDLE]) + trace_config(1, (40, 0, 0, 0), 1) \
        + trace_trigger(1, 40, 10, 1.0) + trace_trigger(1, 2, 150, 1.0) \
        + trace_config(0, (0, 0, 0, 0), 1) + trace_trigger(1, 2, 10, 1.0) \
        + protected(ID_TRACE_READ, b"\0\0\x09") + trace_op(3) + replay(0)
    s["master_missing_joint"] = bytes([MASTER]) + cycles(2, 0x01) + cycles(2)
    s["boot_timeouts"] = bytes([BOOT]) + timeouts(3) + raw(ID_COMMAND, 5, bytes(5))
    return s


# --- param_service operations (fuzz_param_service.c) ------------------------------------
def request(op: int, name: str, value: bytes = b"\x02") -> bytes:
    return bytes([op]) + pid(name) + value


def p_cycles(n: int, flags: int = 0) -> bytes:
    return bytes([8 | (n - 1) << 4, flags])


def p_command(cmd: int) -> bytes:
    return bytes([9 | cmd << 4])


def write_read(name: str, value: bytes) -> bytes:
    return bytes([15]) + pid(name) + value


def param_seeds() -> dict[str, bytes]:
    s: dict[str, bytes] = {}
    names = sorted(PARAM, key=PARAM.get)
    for start, sname in enumerate(START_NAMES):
        s[f"{sname}_read_write"] = bytes([start]) + request(READ, "tau_max1") \
            + write_read("tau_max1", value_between(0.5)) + write_read("ts", value_default())
    for i in range(0, len(names), 8):  # every parameter written in IDLE, a few per seed
        chunk = names[i:i + 8]
        s[f"idle_write_{chunk[0]}"] = bytes([IDLE]) + b"".join(
            write_read(n, value_between(0.37)) + write_read(n, value_max()) for n in chunk)
    s["running_live_writes"] = bytes([RUNNING]) + write_read("rho1", value_between(0.2)) \
        + p_cycles(4) + write_read("tau_max2", value_min()) + p_cycles(4) \
        + write_read("law", value_max())
    s["idle_save_reboot"] = bytes([IDLE]) + write_read("k_star", value_between(0.6)) \
        + request(SAVE, "ts") + bytes([12]) + request(READ, "store_sequence")
    s["idle_cut_saves"] = bytes([IDLE]) + request(SAVE, "ts") \
        + write_read("rho2", value_between(0.4)) + bytes([14, 5]) + bytes([14 | 1 << 4, 9]) \
        + bytes([14, 30])
    s["store_fault_restore"] = bytes([STORE_FAULT]) + request(RESTORE, "ts") + request(SAVE, "ts") \
        + bytes([12])
    s["idle_stale_and_raw"] = bytes([IDLE]) + request(READ, "ts") + bytes([11]) \
        + bytes([10 | 2 << 4]) + bytes(range(8)) + bytes([10 | 1 << 4, 5]) + bytes(8)
    s["deserialise_modes"] = bytes([IDLE]) + bytes([13]) + u16(40) + bytes(range(40)) \
        + bytes([13 | 1 << 4]) + bytes([3]) + pid("rho1") + value_max() \
        + bytes([13 | 2 << 4]) + bytes([7]) + bytes(6) \
        + bytes([13 | 3 << 4]) + bytes([1]) + bytes(6) + bytes([9]) + u16(100)
    s["armed_locked"] = bytes([ARMED]) + write_read("joint_ratio", value_raw(20.0)) \
        + request(SAVE, "ts") + p_command(START) + p_cycles(12) + p_command(DISARM) \
        + request(SAVE, "ts")
    for k in range(5):  # each supervision limit out of its range, the others in
        limits = [3, 20, 50, 5, 1000]
        limits[k] = 0
        s[f"port_limit_{k}"] = bytes([IDLE, 12 | 8 << 4]) + b"".join(u16(v) for v in limits)
    s["port_configurations"] = bytes([IDLE, 12 | 8 << 4]) + b"".join(u16(v) for v in (3, 20, 50, 5, 1000)) \
        + bytes([12 | 11 << 4]) + b"".join(u16(v) for v in (3, 20, 50, 5, 1000)) + bytes([1]) \
        + f32(700.0) + u16(7) + bytes([12 | 8 << 4]) + u16(0) + u16(20) + u16(50) + u16(5) + u16(1000)
    s["bad_values"] = bytes([IDLE]) + write_read("ts", value_raw(float("nan"))) \
        + write_read("joint_ratio", value_raw(2.5)) + write_read("rho1", bytes([4])) \
        + write_read("rho1", bytes([5])) + request(WRITE, "store_state") \
        + bytes([WRITE, 0xF0, 0xEE]) + f32(1.0)
    return s


# --- param_store operations (fuzz_param_store.c) ----------------------------------------
GEOMETRIES = ((256, 8, 8), (2048, 2, 8), (64, 16, 32), (128, 4, 1), (16, 4, 8), (512, 2, 16))
MAGIC = 0x50434448


def store_copy(sequence: int, payload: bytes, write_unit: int) -> bytes:
    """A copy as param_store.c writes it (tests/store/medium.py encode_copy)."""
    fields = struct.pack("<III", MAGIC, sequence, len(payload))
    head = fields + struct.pack("<I", zlib.crc32(fields + payload) & 0xFFFFFFFF)
    span = -(-16 // write_unit) * write_unit
    return head.ljust(span, b"\xff") + payload


def image(geometry: int, fill: int, slot_a: bytes = b"", slot_b: bytes = b"") -> bytes:
    return bytes([geometry, fill]) + u16(len(slot_a)) + slot_a + u16(len(slot_b)) + slot_b


def s_save(n: int, seed: int) -> bytes:
    return bytes([0]) + u16(n) + bytes([seed])


def s_cut_save(cut: int, n: int, seed: int, tear: bool) -> bytes:
    return bytes([1 | (2 if tear else 0) << 4, cut]) + u16(n) + bytes([seed])


def store_seeds() -> dict[str, bytes]:
    s: dict[str, bytes] = {}
    for g, (page, count, wu) in enumerate(GEOMETRIES):
        slot = page * count // 2
        span = -(-16 // wu) * wu
        n = min(100, slot - span)
        s[f"g{g}_erased_saves"] = image(g, 0xFF) + s_save(n, 1) + s_save(n // 2, 2) + s_save(n, 3) \
            + bytes([2]) + u16(n // 3)
        s[f"g{g}_cut_saves"] = image(g, 0xFF) + s_save(n, 1) + b"".join(
            s_cut_save(k, n, 10 + k, k % 2 == 1) for k in range(0, 12, 2))
        s[f"g{g}_valid_copies"] = image(g, 0xFF, store_copy(7, bytes(range(n)), wu),
                                        store_copy(8, bytes(n // 2), wu)) + s_save(n, 4) + bytes([3])
        s[f"g{g}_cut_erase"] = image(g, 0xFF) + s_save(n, 1) + s_save(n, 2) \
            + bytes([4 | 1 << 4, 1]) + s_save(n, 3) + bytes([4, 0]) + bytes([8, 9])
    s["g0_damaged_copy"] = image(0, 0xFF, store_copy(3, b"abc" * 20, 8)[:-1] + b"!") + bytes([6]) \
        + s_save(60, 9) + bytes([6])
    s["g0_flips"] = image(0, 0xFF) + s_save(200, 5) + bytes([5 | 3 << 4]) + u16(3) \
        + bytes([5 | 1 << 4]) + u16(40) + bytes([6])
    s["g0_parameter_sets"] = image(0, 0xFF) + bytes([7 | 2 << 4, 5, 100, 9, 30]) + bytes([6]) \
        + bytes([7 | 4 << 4, 3]) + bytes([6])
    s["g0_other_geometries"] = image(0, 0xFF) + s_save(50, 1) + bytes([9]) + u16(256) \
        + bytes([8, 8]) + bytes([9]) + u16(100) + bytes([3, 8]) + bytes([9]) + u16(4096) \
        + bytes([2, 128])
    s["g1_random_image"] = image(1, 0x00, bytes(range(256)) * 2, b"HDCP" + bytes(60)) + bytes([6])
    s["g2_too_large"] = image(2, 0xFF) + s_save(2000, 1) + s_save(480, 2) + bytes([6])
    return s


# --- unpack (fuzz_unpack.c): message index (sorted by frame ID) and bytes ----------------
LENGTHS = (3, 5, 4, 8, 8, 8, 8, 8, 8, 8, 8, 8, 8, 8, 8, 7)  # hdc.dbc, by frame ID


def unpack_seeds() -> dict[str, bytes]:
    s: dict[str, bytes] = {}
    for i, length in enumerate(LENGTHS):
        body = bytes((17 * i + 29 * k) & 0xFF for k in range(8))
        s[f"msg{i:02d}_exact"] = bytes([i]) + body[:length]
        s[f"msg{i:02d}_short"] = bytes([i]) + body[:length - 1]
        s[f"msg{i:02d}_long_ones"] = bytes([i]) + b"\xff" * 10
    return s


def all_seeds() -> dict[str, dict[str, bytes]]:
    return {"drive_rx": drive_seeds(), "param_service": param_seeds(),
            "param_store": store_seeds(), "unpack": unpack_seeds()}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=CORPUS, help="corpus root (default: committed)")
    root = ap.parse_args().out
    for harness, seeds in all_seeds().items():
        out = root / harness
        out.mkdir(parents=True, exist_ok=True)
        for old in out.glob("seed_*"):
            old.unlink()
        for name, data in seeds.items():
            (out / f"seed_{name}").write_bytes(data)
        print(f"{harness}: {len(seeds)} seeds in {out}")


if __name__ == "__main__":
    main()
