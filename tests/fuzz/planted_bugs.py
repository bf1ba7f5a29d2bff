"""Bugs planted in copies of the firmware to show that each harness check catches its kind of
defect (issue 14: "the campaign cannot pass vacuously"). Each is a realistic slip in one or
two lines, applied as text replacements that must each match exactly once, so a refactor of
the firmware that moves the code fails the tooling test instead of silently planting
nothing. Each is looked for twice: from the committed seeds (SEED_RUNS) and from nothing."""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Patch:
    path: str      # repository-relative source file
    old: str       # text that must occur exactly once
    new: str


@dataclass(frozen=True)
class PlantedBug:
    name: str
    harness: str
    patches: tuple[Patch, ...]
    caught_by: tuple[str, ...]  # the violation messages that name this defect
    # libFuzzer -runs within which it is found from an empty corpus (the search reaches it,
    # not only a seed): 3-7x what it took when written, with fuzz_build.fuzz's repeatable
    # runs (torque_clamp 77,872, replayed_command 6,356, estop_needs_crc 15,
    # disarm_lifts_estop 51, unvalidated_write 31, store_ignores_crc 10,114, unpack_sign 2,934;
    # the bootloader's, about: install_skips_hash 18,400, signature_ignored 26,300,
    # erase_outside_target 6,900, padding_zero 12, no_repeated_0x78 8,600)
    runs_from_nothing: int


# runs from the committed seeds: every bug here is found while they are replayed
SEED_RUNS = 20_000

BUGS = (
    # the drive clamps at the wire's 655 N m instead of tau_max, and so does the sliding law
    PlantedBug(
        "torque_clamp", "drive_rx",
        (Patch("firmware/drive/drive.c",
               "torque_raw(tau[0], drive->cfg.sliding.tau_max[0])",
               "torque_raw(tau[0], TORQUE_WIRE_LIMIT)"),
         Patch("firmware/drive/drive.c",
               "torque_raw(tau[1], drive->cfg.sliding.tau_max[1])",
               "torque_raw(tau[1], TORQUE_WIRE_LIMIT)"),
         Patch("firmware/core/src/sliding_mode.c",
               "if (u > p->tau_max[i]) {\n            u = p->tau_max[i];",
               "if (u > HDC_R(655.0)) {\n            u = HDC_R(655.0);"),
         Patch("firmware/core/src/sliding_mode.c",
               "} else if (u < -p->tau_max[i]) {\n            u = -p->tau_max[i];",
               "} else if (u < -HDC_R(655.0)) {\n            u = -HDC_R(655.0);")),
        ("TORQUE_CMD torque beyond tau_max",), 300_000),
    # a stale DRIVE_COMMAND (a replay) acts like a new one
    PlantedBug(
        "replayed_command", "drive_rx",
        (Patch("firmware/drive/drive.c",
               "st = check_request(drive, HDC_RX_DRIVE_COMMAND, frame, msg.sequence);\n"
               "    if (!hdc_e2e_status_usable(st)) {",
               "st = check_request(drive, HDC_RX_DRIVE_COMMAND, frame, msg.sequence);\n"
               "    if (!hdc_e2e_status_usable(st) && !refused_as_stale(st)) {"),),
        ("ARMED without an accepted ARM from IDLE",
         "RUNNING without ARM and START accepted after the last DISARM",
         "CLEAR_FAULT did not clear", "the drive left ESTOP without CLEAR_FAULT"), 40_000),
    # EMERGENCY_STOP only with a good CRC (it must stop whatever its E2E status)
    PlantedBug(
        "estop_needs_crc", "drive_rx",
        (Patch("firmware/drive/drive.c",
               "(void)accept(drive, HDC_RX_EMERGENCY_STOP, frame);",
               "if (!accept(drive, HDC_RX_EMERGENCY_STOP, frame)) {\n        return;\n    }"),),
        ("EMERGENCY_STOP did not stop the drive",
         "EMERGENCY_STOP not answered at once by one zero TORQUE_CMD and one ESTOP status"),
        2_000),
    # the stop acted on the bus only at the next SYNC (issue 17, defect 4)
    PlantedBug(
        "estop_waits_for_sync", "drive_rx",
        (Patch("firmware/drive/drive.c",
               "    if (latches || !drive->estop_answered) {",
               "    if ((latches || !drive->estop_answered) && (drive->cycles == 0xFFFFFFFFUL)) {"),),
        ("EMERGENCY_STOP not answered at once by one zero TORQUE_CMD and one ESTOP status",),
        2_000),
    # DISARM also leaves ESTOP: the stop is lifted without CLEAR_FAULT
    PlantedBug(
        "disarm_lifts_estop", "drive_rx",
        (Patch("firmware/drive/drive.c",
               "static void disarm(hdc_drive *drive)\n{\n"
               "    if ((drive->state == HDC_DRIVE_ARMED) || (drive->state == HDC_DRIVE_RUNNING)) {",
               "static void disarm(hdc_drive *drive)\n{\n"
               "    if ((drive->state == HDC_DRIVE_ARMED) || (drive->state == HDC_DRIVE_RUNNING)\n"
               "        || (drive->state == HDC_DRIVE_ESTOP)) {"),),
        ("the drive left ESTOP without CLEAR_FAULT",
         "non-zero torque after EMERGENCY_STOP, before CLEAR_FAULT"), 2_000),
    # a parameter write is committed without validating the whole set
    PlantedBug(
        "unvalidated_write", "param_service",
        (Patch("firmware/drive/param_service.c",
               "st = hdc_params_validate(next, next_limits);",
               "st = HDC_OK;\n    (void)next_limits;"),),
        ("the running parameter set does not validate",
         "a deserialised set does not validate",
         "the drive took a configuration that does not validate"), 2_000),
    # the store takes a copy without checking its CRC
    PlantedBug(
        "store_ignores_crc", "param_store",
        (Patch("firmware/store/param_store.c",
               "ci->valid = (~crc == ci->crc);",
               "ci->valid = true;\n    (void)crc;"),),
        ("the store's load disagrees with what the medium holds",
         "the store loaded a payload that was never saved"), 60_000),
    # FORCE_MEAS.fx is not sign-extended
    PlantedBug(
        "unpack_sign", "unpack",
        (Patch("firmware/protocol/generated/hdc_can.c",
               "dst_p->fx = (int32_t)fx;",
               "dst_p->fx = (int32_t)(fx & 0x00ffffffu);"),),
        ("force_meas: an unpacked signal is outside its bit width",), 20_000),
    # issue 16, the bootloader (fuzz_uds_server): RequestTransferExit commits without
    # comparing the read-back hash
    PlantedBug(
        "install_skips_hash", "uds_server",
        (Patch("firmware/boot/boot_update.c",
               "    if (!hdc_boot_digest_equal(digest, u->header.payload_sha256, "
               "(uint32_t)HDC_BOOT_SHA256_BYTES)) {\n        return refuse(u, HDC_BOOT_R_HASH,",
               "    if (!hdc_boot_digest_equal(digest, digest, "
               "(uint32_t)HDC_BOOT_SHA256_BYTES)) {\n        return refuse(u, HDC_BOOT_R_HASH,"),),
        ("the server installed an image whose payload hash does not verify",), 100_000),
    # a failed Ed25519 check is taken as good (a copy-paste slip in the reason)
    PlantedBug(
        "signature_ignored", "uds_server",
        (Patch("firmware/boot/boot_image.c",
               "        r = HDC_BOOT_R_SIGNATURE;",
               "        r = HDC_BOOT_OK;"),),
        ("the server installed an image whose signature does not verify",), 150_000),
    # the erase takes any slot of the map, and the slot writer's page erase no longer checks
    # that its page lies in the slot: the protected image goes
    PlantedBug(
        "erase_outside_target", "uds_server",
        (Patch("firmware/boot/boot_update.c",
               "if (hdc_boot_map_slot_of(address, size) != u->target) {",
               "if (hdc_boot_map_slot_of(address, size) == HDC_BOOT_SLOT_NONE) {"),
         Patch("firmware/boot/boot_slots.c",
               "if (!is_open(w) || !in_slot(rel, 1U)) {",
               "if (!is_open(w)) {")),
        ("the server erased a page outside the target slot",), 40_000),
    # ISO-TP pads with zeros (no CAN stuff-bit saving, and the kernel's CHK_PAD_DATA refuses it)
    PlantedBug(
        "padding_zero", "uds_server",
        (Patch("firmware/boot/isotp.c",
               "(void)memset(out->data, (int)tp->cfg.padding, sizeof out->data);",
               "(void)memset(out->data, 0, sizeof out->data);"),),
        ("a frame from the server is not padded with 0xAA",), 2_000),
    # the 0x78 is sent once and never again: a long erase outlasts the tester's P2*
    PlantedBug(
        "no_repeated_0x78", "uds_server",
        (Patch("firmware/boot/uds_server.c",
               "((uint32_t)(now_ms - srv->pending_78_ms) >= ((uint32_t)srv->cfg.p2_star_ms / 2U))",
               "((uint32_t)(now_ms - srv->pending_78_ms) >= 0xFFFFFFFFUL)"),),
        ("no answer within P2* after a 0x78 (responsePending)",), 50_000),
)
