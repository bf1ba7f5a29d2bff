#!/usr/bin/env python3
"""The README's measured figures, written from the commands that measure them.

    .venv/bin/python tools/readme_figures.py              rewrite the arm-sizes region from
                                                          a fresh `make firmware-arm`
    .venv/bin/python tools/readme_figures.py --oneshot    and the oneshot-speed region from
                                                          tools/oneshot_speed.py (this machine)
    .venv/bin/python tools/readme_figures.py --check      exit 1 when the arm-sizes region is
                                                          not what `make firmware-arm` prints

Each figure sits in a generated region of README.md (protocol.readme_regions), so a hand edit
there is overwritten and drift is a difference: tests/firmware/test_readme_figures.py runs
`make firmware-arm` (a few seconds) and compares. The one-shot time is this machine's and
its load's: it is written when asked, and only its form is checked."""
from __future__ import annotations

import argparse
import re
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from protocol.readme_regions import regions, splice  # noqa: E402

README = REPO / "README.md"
ARM_REGION, ONESHOT_REGION = "arm-sizes", "oneshot-speed"


@dataclass(frozen=True)
class ArmSizes:
    core_text: int          # the control core's code, bytes
    application_text: int   # protocol, drive application and store
    data_bss: int           # of both (the firmware keeps its state in the port's structs)
    flash: int              # the STM32G474 application, as linked for slot A
    flash_total: int        # a slot's payload budget
    ram: int
    ram_total: int
    stack: int
    boot: int               # the STM32G474 bootloader (boot info block included)
    boot_total: int


def parse_arm_sizes(output: str) -> ArmSizes:
    """The figures of `make firmware-arm`'s output (arm-none-eabi-size -t, the image budgets)."""
    totals = re.findall(r"^\s*(\d+)\s+(\d+)\s+(\d+)\s+\d+\s+[0-9a-f]+\s+\(TOTALS\)$", output, re.M)
    flash = re.search(r"slot A payload\s+0x[0-9A-Fa-f]+\s+(\d+)\s+(\d+)", output)
    ram = re.search(r"slot A payload.*\n\s*RAM\s+(\d+) of (\d+) bytes.*stack (\d+)", output)
    boot = re.search(r"bootloader total\s+0x[0-9A-Fa-f]+\s+(\d+)\s+(\d+)", output)
    if len(totals) != 2 or flash is None or ram is None or boot is None:
        raise ValueError("`make firmware-arm` printed no size totals or image budgets: "
                         f"got\n{output[-2000:]}")
    (core, d1, b1), (app, d2, b2) = ((int(x) for x in t) for t in totals)
    return ArmSizes(core, app, d1 + b1 + d2 + b2, int(flash.group(2)), int(flash.group(1)),
                    int(ram.group(1)), int(ram.group(2)), int(ram.group(3)),
                    int(boot.group(2)), int(boot.group(1)))


def measure_arm_sizes() -> ArmSizes:
    r = subprocess.run(["make", "--no-print-directory", "firmware-arm"], cwd=REPO,
                       capture_output=True, text=True, timeout=900)
    if r.returncode != 0:
        raise RuntimeError(f"make firmware-arm failed:\n{r.stdout[-2000:]}{r.stderr[-2000:]}")
    return parse_arm_sizes(r.stdout)


def arm_text(s: ArmSizes) -> str:
    data = "no data or bss" if s.data_bss == 0 else f"{s.data_bss:,} B of data and bss"
    return (f"Cortex-M4F sizes (`make firmware-arm`): control core {s.core_text:,} B of code; "
            f"protocol, drive application and store {s.application_text:,} B; {data} (all "
            "state lives in structs the port owns). The STM32G474 application: "
            f"{s.flash:,} B of a slot's {s.flash_total:,} B ({100.0 * s.flash / s.flash_total:.1f} %), "
            f"{s.ram:,} B of RAM ({100.0 * s.ram / s.ram_total:.1f} % of "
            f"{s.ram_total // 1024} KiB, of which {s.stack // 1024} KiB is the stack in CCM SRAM; "
            f"no heap); its bootloader: {s.boot:,} B of {s.boot_total:,} B "
            f"({100.0 * s.boot / s.boot_total:.1f} %).\n")


def oneshot_text(figure: str) -> str:
    return (f"One-shot speed ({figure}, measured by `tools/oneshot_speed.py` on the 2-core "
            "development machine under its usual load): fast enough to loop over a few "
            "parameters; `\\;` chains several commands on one connection.\n")


ONESHOT_FORM = re.compile(r"^One-shot speed \(`hdcon -i loopback get rho1`, \d+ runs: median "
                          r"\d+\.\d\d s \(fastest \d+\.\d\d s, slowest \d+\.\d\d s\), measured by ")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="compare, do not write")
    ap.add_argument("--oneshot", action="store_true", help="also time the one-shot call")
    args = ap.parse_args(argv)
    text = README.read_text()
    want = {ARM_REGION: arm_text(measure_arm_sizes())}
    if args.oneshot:
        sys.path.insert(0, str(REPO / "tools"))
        from oneshot_speed import measure
        want[ONESHOT_REGION] = oneshot_text(measure().text())
    if args.check:
        have = regions(text, "README.md")
        stale = [name for name, content in want.items() if have.get(name) != content]
        for name in stale:
            print(f"README.md region {name} is stale:\n  has:  {have.get(name)!r}\n"
                  f"  make: {want[name]!r}")
        return 1 if stale else 0
    README.write_text(splice(text, want, "README.md"))
    print(f"README.md: {', '.join(want)} rewritten")
    return 0


if __name__ == "__main__":
    sys.exit(main())
