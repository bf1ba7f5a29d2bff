"""Where the Cortex-M4F tests find their tools and the image."""
from __future__ import annotations

import shutil
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
PORT_MK = "firmware/ports/mps2_an386/port.mk"
IMAGE = REPO / "build" / "mps2_an386" / "image.elf"
QEMU = shutil.which("qemu-system-arm")
ARM_CC = shutil.which("arm-none-eabi-gcc")
QEMU_RUN = [str(QEMU), "-M", "mps2-an386", "-nographic", "-semihosting"]
