"""Run a command inside a VM whose kernel has vcan, for machines whose own kernel has none.

virtme-ng (`vng`) boots Debian's kernel under QEMU with this machine's root file system shared
read-only (the repository read-write), so the same venv and build tree are used inside. KVM
hangs on these machines, so QEMU's TCG is used (see ../shared/notes/vcan-on-these-machines.md).
Inside, vcan0 is created before the command runs; the command's exit code comes back."""
from __future__ import annotations

import glob
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
DEBIAN_PACKAGES = "qemu-system-x86 linux-image-amd64 busybox-static can-utils"


class VmUnavailable(RuntimeError):
    """What is missing to boot the VM, and how to install it."""


def _kernel() -> str:
    kernels = sorted(glob.glob("/boot/vmlinuz-*"))
    if not kernels:
        raise VmUnavailable("no kernel in /boot: install Debian's `linux-image-amd64` "
                            f"(apt-get install {DEBIAN_PACKAGES})")
    return kernels[-1]


def _vng() -> str:
    bindir = Path(sys.executable).parent
    vng = bindir / "vng"
    if not vng.exists():
        raise VmUnavailable(f"{vng} is missing: `{sys.executable} -m pip install virtme-ng`")
    return str(vng)


def check() -> tuple[str, str]:
    """vng and the kernel to boot, or VmUnavailable naming what to install."""
    for tool in ("qemu-system-x86_64", "busybox", "candump"):
        if shutil.which(tool) is None:
            raise VmUnavailable(f"{tool} is missing: apt-get install {DEBIAN_PACKAGES}")
    return _vng(), _kernel()


def run_in_vm(command: str, *, channel: str = "vcan0", memory: str = "2G", cpus: int = 2) -> int:
    """Boot, load vcan (and can-isotp), create `channel`, run `command` from the repository
    root; return its exit code."""
    vng, kernel = check()
    # can-isotp: the kernel's ISO-TP, the cross-check of the drive's own framing (issue 16)
    inner = (f"modprobe vcan && {{ modprobe can-isotp || echo 'hil.bench.vm: no can-isotp "
             f"module in this kernel'; }} && ip link add dev {channel} type vcan && "
             f"ip link set up {channel} && cd {shlex.quote(str(REPO))} && {command}")
    env_path = f"{Path(sys.executable).parent}:/usr/sbin:/usr/bin:/sbin:/bin"
    argv = [vng, "-r", kernel, "--disable-kvm", "--force-9p", "--memory", memory,
            "--cpus", str(cpus), "--rwdir", str(REPO), "--", inner]
    print(f"hil.bench.vm: booting {Path(kernel).name} under QEMU (TCG, about 30 s) to get {channel}",
          flush=True)
    # relay the guest's output through a pipe: given our stdout itself, QEMU's console reopens
    # it and truncates a log file that it was redirected to (what CI does)
    proc = subprocess.Popen(argv, env={"PATH": env_path, "HOME": "/tmp", "TERM": "dumb",
                                       "MPLCONFIGDIR": "/tmp/matplotlib"},
                            stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT)
    assert proc.stdout is not None
    for line in iter(proc.stdout.readline, b""):
        sys.stdout.write(line.decode(errors="replace"))
        sys.stdout.flush()
    return proc.wait()
