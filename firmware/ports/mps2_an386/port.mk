# Cortex-M4F test image for QEMU's mps2-an386: the portable firmware over golden inputs,
# printed through semihosting (tests/arm compares it with the native build bit for bit), and
# its instruction counts per tick (bench-arm).
#
#   make arm-qemu-image   build $(BUILD)/mps2_an386/image.elf and print its flash/RAM use
#   make bench-arm        run the image's bench under QEMU -icount shift=0
#
# Included by the top-level Makefile after its variables (it uses CORE_SRCS, PROTO_SRCS,
# DRIVE_SRCS, WARN, FPFLAGS, INCLUDES, ARM_CC, BUILD, VPY and the targets venv and
# $(BUILD)/native/libhdc_f32.so); before the include exists:
#   make -f Makefile -f firmware/ports/mps2_an386/port.mk arm-qemu-image
ifndef HDC_MPS2_AN386_PORT_MK
HDC_MPS2_AN386_PORT_MK := 1

ifndef CORE_SRCS
$(error firmware/ports/mps2_an386/port.mk: include it after the top-level Makefile defines CORE_SRCS, WARN, FPFLAGS, INCLUDES, ARM_CC, BUILD and VPY)
endif

# Whatever the including Makefile's default goal is, it stays (restored at the end).
M4_SAVED_DEFAULT_GOAL := $(.DEFAULT_GOAL)

M4_DIR      := firmware/ports/mps2_an386
M4_BUILD    := $(BUILD)/mps2_an386
M4_IMAGE    := $(M4_BUILD)/image.elf
M4_GOLDEN   := $(M4_BUILD)/golden.h
M4_SIZE     := $(patsubst %gcc,%size,$(ARM_CC))
M4_NM       := $(patsubst %gcc,%nm,$(ARM_CC))
M4_QEMU     ?= qemu-system-arm
M4_QEMU_RUN := $(M4_QEMU) -M mps2-an386 -nographic -semihosting
# The target's flags (-O2, hard float, newlib's semihosting library); sections per function
# so that the linker drops what the image does not call.
M4_FLAGS    := -mcpu=cortex-m4 -mfpu=fpv4-sp-d16 -mfloat-abi=hard -mthumb -O2 \
               --specs=rdimon.specs -ffunction-sections -fdata-sections

M4_PORT_SRCS := $(sort $(wildcard $(M4_DIR)/*.c))
M4_FW_SRCS   := $(CORE_SRCS) $(PROTO_SRCS) $(DRIVE_SRCS) $(STORE_SRCS)
M4_FW_OBJS   := $(patsubst %.c,$(M4_BUILD)/obj/%.o,$(M4_FW_SRCS))
M4_OBJS      := $(M4_FW_OBJS) $(patsubst %.c,$(M4_BUILD)/obj/%.o,$(M4_PORT_SRCS))

.PHONY: arm-qemu-image bench-arm

arm-qemu-image: $(M4_IMAGE)
	@$(M4_SIZE) $(M4_IMAGE)
	@$(M4_SIZE) $(M4_IMAGE) | awk 'NR == 2 { \
	    printf "mps2-an386 test image: flash %d bytes (text %d + data %d), RAM %d bytes (data %d + bss %d,\n", $$1 + $$2, $$1, $$2, $$2 + $$3, $$2, $$3; \
	    printf "  the bss including the 16384-byte reset stack of link.ld; crt0 then runs main on QEMU'"'"'s PSRAM top)\n" }'
	@$(M4_NM) -S -t d $(M4_IMAGE) | awk '/ hdc_golden_/ { s += $$2 } END { printf "  golden data (inputs, configurations) in that flash: %d bytes\n", s }'
	@$(M4_SIZE) -t $(M4_FW_OBJS) | awk 'END { printf "  the firmware objects of this build (core, protocol, drive; before --gc-sections): text %d, data %d, bss %d\n", $$1, $$2, $$3 }'

bench-arm: $(M4_IMAGE)
	@command -v $(M4_QEMU) >/dev/null || { echo "bench-arm needs $(M4_QEMU): apt-get install qemu-system-arm"; exit 1; }
	timeout 600 $(M4_QEMU_RUN) -icount shift=0 -kernel $(M4_IMAGE) -append bench
	@$(M4_SIZE) $(M4_IMAGE)

$(M4_IMAGE): $(M4_OBJS) $(M4_DIR)/link.ld
	$(ARM_CC) $(M4_FLAGS) -T $(M4_DIR)/link.ld -Wl,--gc-sections -Wl,-Map,$(M4_BUILD)/image.map \
	    $(M4_OBJS) -lm -o $@

$(M4_BUILD)/obj/%.o: %.c
	@mkdir -p $(dir $@)
	$(ARM_CC) $(WARN) $(FPFLAGS) $(M4_FLAGS) $(INCLUDES) -I$(M4_DIR) -I$(M4_BUILD) -MMD -MP \
	    -c $< -o $@

# main.c includes the generated golden.h: it must exist before the first compile
$(M4_BUILD)/obj/$(M4_DIR)/main.o: $(M4_GOLDEN)

# Golden inputs: the paper task recorded with the native float32 library
$(M4_GOLDEN): $(wildcard hil/*.py hil/scenarios/*.toml) $(BUILD)/native/libhdc_f32.so \
              $(BUILD)/native/hdc_f32.cdef | venv
	@mkdir -p $(dir $@)
	$(VPY) -m hil.experiments.arm_golden --out $@

-include $(M4_OBJS:.o=.d)

.DEFAULT_GOAL := $(M4_SAVED_DEFAULT_GOAL)
endif
