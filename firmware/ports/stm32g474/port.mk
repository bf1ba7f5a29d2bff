# STM32G474 drive image (Cortex-M4F, 170 MHz, 512 KiB flash, 128 KiB SRAM, FDCAN1).
#
#   make stm32-image       build $(BUILD)/stm32g474/drive.{elf,bin,hex}, print flash/RAM use
#                          (fails when over 512 KiB / 128 KiB); `make firmware-arm` does it too
#   make flash             program + verify + reset through an ST-LINK (openocd)
#   make stm32-host-test   the driver tests against the register-level fakes (tests/stm32)
#
# Options: G4_CYCLE_MASTER=1 (the drive sends SYNC itself), G4_HSE_HZ=8000000 (the board's
# crystal; a multiple of 4 MHz up to 64 MHz), OPENOCD=/path/to/openocd.
#
# Included by the top-level Makefile after its variables (CORE_SRCS, PROTO_SRCS, DRIVE_SRCS,
# STORE_SRCS, WARN, FPFLAGS, INCLUDES, ARM_CC, ARM_FLAGS, BUILD, VPY and the target venv).
ifndef HDC_STM32G474_PORT_MK
HDC_STM32G474_PORT_MK := 1

ifndef CORE_SRCS
$(error firmware/ports/stm32g474/port.mk: include it after the top-level Makefile defines CORE_SRCS, WARN, FPFLAGS, INCLUDES, ARM_CC, ARM_FLAGS and BUILD)
endif

G4_SAVED_DEFAULT_GOAL := $(.DEFAULT_GOAL)

G4_DIR       := firmware/ports/stm32g474
G4_BUILD     := $(BUILD)/stm32g474
G4_ELF       := $(G4_BUILD)/drive.elf
G4_BIN       := $(G4_BUILD)/drive.bin
G4_HEX       := $(G4_BUILD)/drive.hex
G4_SIZE      := $(patsubst %gcc,%size,$(ARM_CC))
G4_OBJCOPY   := $(patsubst %gcc,%objcopy,$(ARM_CC))
OPENOCD      ?= openocd
G4_CYCLE_MASTER ?= 0
G4_HSE_HZ    ?= 24000000

# Budgets of the part (RM0440 2.4): flash less the 8 KiB parameter store, all of the SRAM
G4_FLASH_TOTAL := 524288
G4_FLASH_IMAGE := 516096
G4_RAM_TOTAL   := 131072

G4_DEFS      := -DHDC_G4_CYCLE_MASTER=$(G4_CYCLE_MASTER) -DHDC_G4_HSE_HZ=$(G4_HSE_HZ)UL
# No C library start-up (startup.c is the whole of it); newlib-nano only for memcpy/memset
# the compiler may call, libm for the core, libgcc for 64-bit division.
G4_LDFLAGS   := -nostartfiles --specs=nano.specs --specs=nosys.specs -T $(G4_DIR)/link.ld \
                -Wl,--gc-sections -Wl,-Map,$(G4_BUILD)/drive.map

G4_PORT_SRCS := $(sort $(wildcard $(G4_DIR)/*.c))
G4_FW_SRCS   := $(CORE_SRCS) $(PROTO_SRCS) $(DRIVE_SRCS) $(STORE_SRCS)
G4_OBJS      := $(patsubst %.c,$(G4_BUILD)/obj/%.o,$(G4_FW_SRCS) $(G4_PORT_SRCS))

.PHONY: stm32-image flash stm32-host-test

# `make firmware-arm` builds the drive image as well
firmware-arm: stm32-image

stm32-image: $(G4_ELF) $(G4_BIN) $(G4_HEX)
	@$(G4_SIZE) -A $(G4_ELF) | awk -v ftot=$(G4_FLASH_TOTAL) -v fimg=$(G4_FLASH_IMAGE) -v rtot=$(G4_RAM_TOTAL) ' \
	    $$1 == ".vectors" || $$1 == ".text" || $$1 == ".ARM.exidx" { flash += $$2 } \
	    $$1 == ".data" { flash += $$2; data = $$2 } \
	    $$1 == ".bss" { bss = $$2 } \
	    $$1 == ".stack" { stack = $$2 } \
	    END { ram = data + bss + stack; \
	      printf "STM32G474 drive image %s:\n", "$(G4_ELF)"; \
	      printf "  flash %d of %d bytes (%.1f %%; the last 8192 are the parameter store, the image may use %d)\n", flash, ftot, 100.0 * flash / ftot, fimg; \
	      printf "  RAM   %d of %d bytes (%.1f %%): data %d + bss %d in SRAM1+SRAM2 (98304), stack %d = all of CCM SRAM\n", ram, rtot, 100.0 * ram / rtot, data, bss, stack; \
	      if (flash > fimg || ram > rtot) { print "  OVER BUDGET"; exit 1 } }'
	@awk -F'\t' '$$1 ~ /:main$$/ { printf "  main() frame %d bytes on that stack (holds the drive state; -fstack-usage)\n", $$2 }' \
	    $(G4_BUILD)/obj/$(G4_DIR)/main.su

$(G4_ELF): $(G4_OBJS) $(G4_DIR)/link.ld
	$(ARM_CC) $(ARM_FLAGS) $(G4_LDFLAGS) $(G4_OBJS) -lm -o $@

$(G4_BIN): $(G4_ELF)
	$(G4_OBJCOPY) -O binary $< $@

$(G4_HEX): $(G4_ELF)
	$(G4_OBJCOPY) -O ihex $< $@

$(G4_BUILD)/obj/%.o: %.c
	@mkdir -p $(dir $@)
	$(ARM_CC) $(WARN) $(FPFLAGS) $(ARM_FLAGS) $(INCLUDES) -I$(G4_DIR) $(G4_DEFS) -fstack-usage \
	    -MMD -MP -c $< -o $@

# Program, verify, reset (ST-LINK on SWD). The parameter store's pages are not in the image,
# so openocd leaves them (and the stored parameters) alone.
flash: $(G4_ELF)
	@command -v $(OPENOCD) >/dev/null 2>&1 || { \
	    echo "make flash needs openocd (apt-get install openocd) and an ST-LINK connected to the board's SWD"; exit 1; }
	$(OPENOCD) -f interface/stlink.cfg -f target/stm32g4x.cfg -c "program $(G4_ELF) verify reset exit"

stm32-host-test: venv
	$(VPY) -m pytest -q tests/stm32

-include $(G4_OBJS:.o=.d)

.DEFAULT_GOAL := $(G4_SAVED_DEFAULT_GOAL)
endif
