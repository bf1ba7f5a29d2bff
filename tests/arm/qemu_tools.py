"""Where the Cortex-M4F tests find their tools and the image."""
from __future__ import annotations

import shutil
import subprocess
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
PORT_MK = "firmware/ports/mps2_an386/port.mk"
IMAGE = REPO / "build" / "mps2_an386" / "image.elf"
QEMU = shutil.which("qemu-system-arm")
ARM_CC = shutil.which("arm-none-eabi-gcc")
QEMU_RUN = [str(QEMU), "-M", "mps2-an386", "-nographic", "-semihosting"]


def run_image(image: Path, *args: str, timeout: float) -> subprocess.CompletedProcess[str]:
    """QEMU runs `image` to its semihosting exit; what the image wrote comes back as stdout.
    QEMU's stdout is a file, not a pipe: with -nographic its stdio chardev writes
    non-blocking and drops what a full pipe cannot take, so on a loaded machine, with the
    reader descheduled, lines went missing ("tick 1209 out of order"). A file never blocks."""
    with tempfile.TemporaryFile(mode="w+", prefix="hdc-qemu-") as out:
        proc = subprocess.run([*QEMU_RUN, *args, "-kernel", str(image)], stdin=subprocess.DEVNULL,
                              stdout=out, stderr=subprocess.PIPE, text=True, timeout=timeout)
        out.seek(0)
        text = out.read()
    return subprocess.CompletedProcess(proc.args, proc.returncode, text, proc.stderr)
