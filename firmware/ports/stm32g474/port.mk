# STM32G474 port (Cortex-M4F, 170 MHz, 512 KiB flash, 128 KiB SRAM, FDCAN1): what the
# bootloader and the drive application images share. The images themselves (make bootloader,
# make image, make stm32-image) are built by boot.mk beside this file, which the top-level
# Makefile includes after the boot core's firmware/boot/boot.mk.
#
#   make flash             program build/stm32g474/factory.hex (bootloader + slot A) through
#                          an ST-LINK (openocd): the first time; after it, `hdcon flash` over CAN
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
G4_SIZE      := $(patsubst %gcc,%size,$(ARM_CC))
G4_OBJCOPY   := $(patsubst %gcc,%objcopy,$(ARM_CC))
OPENOCD      ?= openocd
G4_CYCLE_MASTER ?= 0
G4_HSE_HZ    ?= 24000000

# The flash map (firmware/boot/boot_map.h, design section 1)
G4_FLASH_TOTAL  := 524288
G4_BOOT_BYTES   := 49152
G4_SLOT_PAYLOAD := 212480
G4_RAM_TOTAL    := 131072

# Which port file goes into which image: every .c of the port is in exactly one list
# (tests/stm32/test_port_rules.py checks it).
G4_COMMON_SRCS := $(addprefix $(G4_DIR)/,board.c fdcan.c g4_flash.c g4_mailbox.c)
G4_APP_PORT_SRCS := $(addprefix $(G4_DIR)/,startup.c main.c drive_port.c drive_uds.c wwdg.c)
G4_BOOT_PORT_SRCS := $(addprefix $(G4_DIR)/,boot_startup.c boot_main.c boot_port.c g4_rng.c)

G4_DEFS      := -DHDC_G4_CYCLE_MASTER=$(G4_CYCLE_MASTER) -DHDC_G4_HSE_HZ=$(G4_HSE_HZ)UL
G4_INCLUDES  := $(INCLUDES) -Ifirmware/boot -I$(G4_DIR)
# No C library start-up (the startup files are the whole of it); newlib-nano only for
# memcpy/memset the compiler may call, libm for the core, libgcc for 64-bit division.
# max-page-size=8: with the default 64 KiB "page" ld maps the ELF headers into the first
# segment when there is room below it (0x0800Bxxx, the bootloader's pages, for a slot image)
# and a programmer would write them there.
G4_LDFLAGS   := -nostartfiles --specs=nano.specs --specs=nosys.specs -L$(G4_DIR) -Wl,--gc-sections \
                -Wl,-z,max-page-size=8

.PHONY: flash stm32-host-test

$(G4_BUILD)/obj/%.o: %.c
	@mkdir -p $(dir $@)
	$(ARM_CC) $(WARN) $(FPFLAGS) $(ARM_FLAGS) $(G4_INCLUDES) $(G4_DEFS) $(G4_EXTRA_DEFS) \
	    -fstack-usage -MMD -MP -c $< -o $@

# Program, verify, reset (ST-LINK on SWD): the bootloader and slot A with its marks
# (factory.hex, boot.mk). The parameter store's pages are in no image, so openocd leaves
# them (and the stored parameters) alone.
flash: $(G4_BUILD)/factory.hex
	@command -v $(OPENOCD) >/dev/null 2>&1 || { \
	    echo "make flash needs openocd (apt-get install openocd) and an ST-LINK connected to the board's SWD"; exit 1; }
	$(OPENOCD) -f interface/stlink.cfg -f target/stm32g4x.cfg -c "program $< verify reset exit"

stm32-host-test: venv
	$(VPY) -m pytest -q tests/stm32

.DEFAULT_GOAL := $(G4_SAVED_DEFAULT_GOAL)
endif
