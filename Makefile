# Top-level build of the hybrid drive: firmware (native and Cortex-M4F), Python venv, tests, demo.
# Every target sets up what it needs; a fresh clone needs no manual step.

SHELL      := /bin/bash
PYTHON     ?= python3
VENV       := .venv
VPY        := $(VENV)/bin/python
BUILD      := build
NATIVE     := $(BUILD)/native
ARMBUILD   := $(BUILD)/arm

CC         ?= gcc
ARM_CC     := arm-none-eabi-gcc
ARM_AR     := arm-none-eabi-ar
ARM_SIZE   := arm-none-eabi-size

# Warnings are errors everywhere; -ffp-contract=off keeps a*b+c unfused so the
# native and the Cortex-M4F builds round the same way.
WARN       := -std=c99 -Wall -Wextra -Werror -pedantic -Wshadow -Wstrict-prototypes \
              -Wmissing-prototypes -Wvla -Wcast-qual -Wdouble-promotion -Wundef
FPFLAGS    := -ffp-contract=off -fno-math-errno
INCLUDES   := -Ifirmware/core/include -Ifirmware/protocol -Ifirmware/protocol/generated -Ifirmware/drive \
              -Ifirmware/drive/generated -Ifirmware/store

CORE_SRCS  := $(sort $(wildcard firmware/core/src/*.c))
PROTO_SRCS := $(sort $(wildcard firmware/protocol/*.c firmware/protocol/generated/*.c))
DRIVE_SRCS := $(sort $(wildcard firmware/drive/*.c firmware/drive/generated/*.c))
STORE_SRCS := $(sort $(wildcard firmware/store/*.c))
FW_HDRS    := $(sort $(wildcard firmware/core/include/hdc/*.h firmware/protocol/*.h \
                firmware/protocol/generated/*.h firmware/drive/*.h firmware/drive/generated/*.h firmware/store/*.h \
                firmware/ports/cffi/*.h))
LIB_SRCS   := $(CORE_SRCS) $(PROTO_SRCS) $(DRIVE_SRCS) $(STORE_SRCS)

ARM_FLAGS  := -mcpu=cortex-m4 -mfpu=fpv4-sp-d16 -mfloat-abi=hard -mthumb -O2 \
              -ffunction-sections -fdata-sections

.PHONY: all native venv test demo robustness campaign hil-vcan vm-deps firmware-arm bench clean check-no-malloc realtime

all: native venv

native: $(NATIVE)/libhdc_f32.so $(NATIVE)/libhdc_f64.so $(NATIVE)/hdc_f32.cdef $(NATIVE)/hdc_f64.cdef \
        $(NATIVE)/hdc-drive

# The drive as a Linux process on SocketCAN (firmware/ports/linux), float32 like the target.
# Only the port's top directory: hdc-boot's sources are in firmware/ports/linux/boot/. The
# application side of flashing (UDS, confirm) comes from the boot core: DRIVE_BOOT_* are set
# by firmware/ports/linux/boot.mk, included below (the recipe expands them when it runs).
LINUX_SRCS := $(sort $(wildcard firmware/ports/linux/*.c))
$(NATIVE)/hdc-drive: $(LINUX_SRCS) $(LIB_SRCS) $(FW_HDRS) $(wildcard firmware/ports/linux/*.h) | $(NATIVE)
	$(CC) $(WARN) $(FPFLAGS) -O2 $(DRIVE_BOOT_CFLAGS) $(INCLUDES) -Ifirmware/ports/linux $(LINUX_SRCS) $(LIB_SRCS) \
	    $(DRIVE_BOOT_INPUTS) -o $@ $(DRIVE_BOOT_LDFLAGS) -lm

# The same sources build in float32 (the target's type) and in double (reference). The
# library carries the Linux port's file-backed flash too, so the in-process drive keeps its
# parameter store in a file exactly like hdc-drive.
SO_SRCS    := $(LIB_SRCS) firmware/ports/linux/flash_file.c
$(NATIVE)/libhdc_f32.so: $(SO_SRCS) $(FW_HDRS) firmware/ports/linux/flash_file.h | $(NATIVE)
	$(CC) $(WARN) $(FPFLAGS) -O2 -fPIC -shared $(INCLUDES) -Ifirmware/ports/linux $(SO_SRCS) -o $@ -lm

$(NATIVE)/libhdc_f64.so: $(SO_SRCS) $(FW_HDRS) firmware/ports/linux/flash_file.h | $(NATIVE)
	$(CC) $(WARN) $(FPFLAGS) -O2 -fPIC -shared -DHDC_REAL_DOUBLE=1 $(INCLUDES) -Ifirmware/ports/linux $(SO_SRCS) -o $@ -lm

# cffi's cdef is the public API header run through the preprocessor with empty
# stand-ins for the standard headers (cffi knows their types itself).
$(NATIVE)/hdc_f32.cdef: $(FW_HDRS) firmware/ports/linux/flash_file.h | $(NATIVE)
	$(CC) -E -P -nostdinc -Ifirmware/ports/cffi/cdef_include $(INCLUDES) -Ifirmware/ports/linux -DHDC_CDEF=1 \
	    firmware/ports/cffi/hdc_api.h -o $@

$(NATIVE)/hdc_f64.cdef: $(FW_HDRS) firmware/ports/linux/flash_file.h | $(NATIVE)
	$(CC) -E -P -nostdinc -Ifirmware/ports/cffi/cdef_include $(INCLUDES) -Ifirmware/ports/linux -DHDC_CDEF=1 \
	    -DHDC_REAL_DOUBLE=1 firmware/ports/cffi/hdc_api.h -o $@

$(NATIVE) $(ARMBUILD):
	mkdir -p $@

venv: $(VENV)/.stamp

$(VENV)/.stamp: requirements.lock pyproject.toml
	test -x $(VPY) || $(PYTHON) -m venv $(VENV)
	$(VPY) -m pip install -q --disable-pip-version-check -r requirements.lock
	$(VPY) -m pip install -q --disable-pip-version-check --no-deps --no-build-isolation -e .
	touch $@

test: native venv check-no-malloc
	$(VPY) -m pytest -q

# The main job: the paper's Section 5 HIL scenario (loopback: firmware in-process over CAN
# frames on a python-can virtual bus; no special kernel). Outputs in out/paper/.
demo: native venv
	$(VPY) -m hil.experiments.paper --out out/paper

# The paper task over real virtual CAN: the firmware as its own process (hdc-drive) on
# vcan0, the bench on python-can's socketcan, candump -l beside them; then the vcan test
# suite. Where this kernel has no vcan it all runs inside a VM (hil/bench/vm.py). The host's
# loopback metrics go in first, for the cross-environment comparison. Outputs: out/vcan/.
hil-vcan: native venv vm-deps
	$(VPY) -m hil.experiments.paper --out out/vcan/host-loopback
	HDC_HOST_METRICS=out/vcan/host-loopback/metrics.json $(VPY) -m hil.bench.vcan --out out/vcan --pytest

# What the VM needs, from Debian, when this kernel has no vcan (installed if we are root).
VM_PACKAGES := qemu-system-x86 linux-image-amd64 busybox-static can-utils
vm-deps:
	@if $(VPY) -c 'import sys; from hil.bench.vcan import socketcan_available; sys.exit(0 if socketcan_available("vcan0") else 1)'; then \
	    command -v candump >/dev/null || { echo "install can-utils (apt-get install can-utils)"; exit 1; }; \
	elif command -v qemu-system-x86_64 >/dev/null && command -v busybox >/dev/null \
	     && command -v candump >/dev/null && ls /boot/vmlinuz-* >/dev/null 2>&1; then :; \
	elif [ "$$(id -u)" = 0 ]; then \
	    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $(VM_PACKAGES) >/dev/null; \
	else \
	    echo "no vcan here and no VM tools: sudo apt-get install $(VM_PACKAGES)"; exit 1; \
	fi

# The dead-beat task on plants unlike the nominal model (masses +-30 %, 2 kg payload).
robustness: native venv
	$(VPY) -m hil.experiments.robustness

# A campaign (hil/campaigns/$(CAMPAIGN).toml) on dask.distributed: a LocalCluster with one
# worker process per core, or SCHEDULER=tcp://HOST:8786; Parquet results, figures and a
# summary in out/campaign/<name>/. Interrupted, it resumes: run it again.
CAMPAIGN  ?= paper_robustness
SCHEDULER ?=
campaign: native venv
	$(VPY) -m hil.campaign run hil/campaigns/$(CAMPAIGN).toml --out out/campaign $(if $(SCHEDULER),--scheduler $(SCHEDULER))

# Real time on this host (no SocketCAN needed): the drive on its own 1 kHz timer and the
# follower, two processes on a python-can udp_multicast bus; the paper task, then a 60 s
# soak. Latency percentiles, deadline misses and metrics are printed, never asserted.
realtime: native venv
	$(VPY) -m hil.bench.realtime --out out/realtime --soak-s 60

# Speed figures, side by side in one run (printed, never asserted).
bench: native venv $(NATIVE)/core_bench
	$(VPY) -m hil.experiments.benchmark

$(NATIVE)/core_bench: firmware/ports/native/core_bench.c $(CORE_SRCS) $(FW_HDRS) | $(NATIVE)
	$(CC) $(WARN) $(FPFLAGS) -O2 $(INCLUDES) firmware/ports/native/core_bench.c $(CORE_SRCS) -o $@ -lm

# Cortex-M4F cross-compile of the portable code (core + protocol): proves it is portable.
ARM_CORE_OBJS  := $(patsubst %.c,$(ARMBUILD)/%.o,$(CORE_SRCS))
ARM_PROTO_OBJS := $(patsubst %.c,$(ARMBUILD)/%.o,$(PROTO_SRCS) $(DRIVE_SRCS) $(STORE_SRCS))
ARM_OBJS       := $(ARM_CORE_OBJS) $(ARM_PROTO_OBJS)

$(ARMBUILD)/%.o: %.c $(FW_HDRS)
	@mkdir -p $(dir $@)
	$(ARM_CC) $(WARN) $(FPFLAGS) $(ARM_FLAGS) $(INCLUDES) -c $< -o $@

$(ARMBUILD)/libhdc_core.a: $(ARM_OBJS)
	rm -f $@ && $(ARM_AR) rcs $@ $^

firmware-arm: $(ARMBUILD)/libhdc_core.a
	@echo "Control core, Cortex-M4F (float32, -O2), code (text) and data size per object:"
	@$(ARM_SIZE) -t $(ARM_CORE_OBJS)
	@echo "Protocol and drive application (E2E, generated pack/unpack, drive states):"
	@$(ARM_SIZE) -t $(ARM_PROTO_OBJS)

# No dynamic allocation anywhere in the firmware.
check-no-malloc:
	@! grep -rnE '\b(malloc|calloc|realloc|free)\s*\(' firmware --include='*.c' --include='*.h' \
	    || (echo "dynamic allocation found in firmware/" && false)

clean:
	rm -rf $(BUILD)

# The Cortex-M4F proof without a board: QEMU mps2-an386 equivalence image and instruction counts.
include firmware/ports/mps2_an386/port.mk

# The STM32G474 drive image (FDCAN, flash store, startup): its own port file.
-include firmware/ports/stm32g474/port.mk

# Reliability (issue 14): libFuzzer harnesses (make fuzz, fuzz-ci), the sanitizer build and its
# tests (make test-sanitize), the MISRA gate and gcc -fanalyzer (make misra, analyze), and the
# fault-injection bench (make faults).
include firmware/fuzz/fuzz.mk
include tests/sanitize/sanitize.mk
include tools/misra/misra.mk
include hil/faults.mk

# Flashing over CAN (issue 16): the portable bootloader core and its cffi library, the Linux
# hdc-boot and native images, the STM32G474 bootloader and signed application images.
-include firmware/boot/boot.mk
-include firmware/ports/linux/boot.mk
-include firmware/ports/stm32g474/boot.mk
