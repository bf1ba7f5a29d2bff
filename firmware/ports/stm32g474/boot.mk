# The STM32G474 images of the flash map (design section 1): the bootloader and the drive
# application linked for slot A and for slot B, signed.
#
#   make bootloader     build/stm32g474/boot.{elf,bin,hex}: size table against its 49,152 B
#   make stm32-image    build/stm32g474/drive_{a,b}.{elf,bin}: size table against a slot's
#                       212,480 B payload (`make firmware-arm` builds both of the above)
#   make image          the above, then drive.hdcimg (slot A and B images, signed: VERSION=1.5.0,
#                       key $HDC_IMAGE_KEY or the development key tools/keys/dev/image.pem, NOT
#                       FOR PRODUCTION) and factory.hex (bootloader + slot A with its installed
#                       and confirmed marks: what `make flash` programs with openocd)
#
# Options: VERSION=MAJOR.MINOR.PATCH (the image's version), BOOT_VERSION=... (the bootloader's
# version string, DID F180, <= 32 characters), BOOT_KEYS=DIR (public keys compiled into the
# bootloader, firmware/boot/boot.mk), and port.mk's G4_CYCLE_MASTER, G4_HSE_HZ.
#
# Included by the top-level Makefile after firmware/boot/boot.mk (BOOT_CORE_SRCS, SODIUM_SRCS,
# SODIUM_CFLAGS, BOOT_INCLUDES) and port.mk (the G4_ variables and the object rule).
ifndef HDC_STM32G474_BOOT_MK
HDC_STM32G474_BOOT_MK := 1

ifndef G4_DIR
$(error firmware/ports/stm32g474/boot.mk: include it after firmware/ports/stm32g474/port.mk)
endif
ifndef BOOT_CORE_SRCS
$(error firmware/ports/stm32g474/boot.mk: include it after firmware/boot/boot.mk)
endif

G4B_SAVED_DEFAULT_GOAL := $(.DEFAULT_GOAL)

G4_GIT        := $(shell git rev-parse --short HEAD 2>/dev/null || echo nogit)
VERSION       ?= 0.1.0
BOOT_VERSION  ?= boot-1.0.0+$(G4_GIT)

G4_BOOT_ELF   := $(G4_BUILD)/boot.elf
G4_APP_ELFS   := $(G4_BUILD)/drive_a.elf $(G4_BUILD)/drive_b.elf
G4_BUNDLE     := $(G4_BUILD)/drive.hdcimg
G4_FACTORY    := $(G4_BUILD)/factory.hex

G4_CORE_OBJS   := $(patsubst %.c,$(G4_BUILD)/obj/%.o,$(BOOT_CORE_SRCS))
G4_SODIUM_OBJS := $(patsubst %.c,$(G4_BUILD)/obj/%.o,$(SODIUM_SRCS))
G4_FW_OBJS     := $(patsubst %.c,$(G4_BUILD)/obj/%.o,$(CORE_SRCS) $(PROTO_SRCS) $(DRIVE_SRCS) $(STORE_SRCS))
G4_COMMON_OBJS := $(patsubst %.c,$(G4_BUILD)/obj/%.o,$(G4_COMMON_SRCS))
G4_APP_OBJS    := $(G4_FW_OBJS) $(G4_COMMON_OBJS) \
                  $(patsubst %.c,$(G4_BUILD)/obj/%.o,$(G4_APP_PORT_SRCS)) $(G4_CORE_OBJS) $(G4_SODIUM_OBJS)
# the bootloader: its port files, the core and libsodium, and the store's CRC-32 (the
# hand-off's check); no control core, protocol, drive or parameter store
G4_BOOT_OBJS   := $(G4_COMMON_OBJS) $(patsubst %.c,$(G4_BUILD)/obj/%.o,$(G4_BOOT_PORT_SRCS)) \
                  $(G4_CORE_OBJS) $(G4_SODIUM_OBJS) $(G4_BUILD)/obj/firmware/store/crc32.o

# The boot core includes libsodium's headers (sodium_glue.c); the port's files that use the
# core do not need them.
$(G4_CORE_OBJS): G4_EXTRA_DEFS += $(BOOT_INCLUDES)
$(G4_CORE_OBJS): $(BOOT_HDRS)

# libsodium under its own warning-clean flags (firmware/boot/boot.mk), warnings still errors
$(G4_SODIUM_OBJS): $(G4_BUILD)/obj/%.o: %.c $(SODIUM_HDRS)
	@mkdir -p $(dir $@)
	$(ARM_CC) $(SODIUM_CFLAGS) $(ARM_FLAGS) -Os -c $< -o $@

# The bootloader's version string is compiled into its boot info block: rebuild on a change.
G4_BOOT_VERSION_STAMP := $(G4_BUILD)/boot_version.txt
$(G4_BOOT_VERSION_STAMP): FORCE
	@mkdir -p $(dir $@)
	@echo '$(BOOT_VERSION)' | cmp -s - $@ || echo '$(BOOT_VERSION)' > $@
$(G4_BUILD)/obj/$(G4_DIR)/boot_port.o: $(G4_BOOT_VERSION_STAMP)
$(G4_BUILD)/obj/$(G4_DIR)/boot_port.o: G4_EXTRA_DEFS += -DHDC_G4_BOOT_VERSION='"$(BOOT_VERSION)"'

.PHONY: bootloader stm32-image image FORCE
FORCE:

# `make firmware-arm` builds the bootloader and the application images (`make image` signs them)
firmware-arm: bootloader stm32-image

# every object is a real target (not an intermediate make may delete after the link)
.SECONDARY: $(G4_APP_OBJS) $(G4_BOOT_OBJS)

# ---- link ---------------------------------------------------------------------------------
# When the bootloader overflows its 48 KiB, it is linked once more into a scratch file
# whose region is 64 KiB larger (build/stm32g474/boot_oversize.elf: NOT bootable, its boot
# info block is not at 0x0800BF00) only to print what it would take; the build still fails.
G4_BOOT_LINK = $(ARM_CC) $(ARM_FLAGS) $(G4_LDFLAGS) -Wl,-Map,$(basename $(1)).map $(G4_BOOT_OBJS) -o $(1)
$(G4_BOOT_ELF): $(G4_BOOT_OBJS) $(G4_DIR)/boot.ld $(G4_DIR)/sections.ld
	@rm -f $(G4_BUILD)/boot_oversize.elf
	$(call G4_BOOT_LINK,$@) -T $(G4_DIR)/boot.ld || { \
	    sed -e 's/LENGTH = 0xBF00/LENGTH = 0x1BF00/' -e 's/ORIGIN = 0x0800BF00/ORIGIN = 0x0801BF00/' \
	        -e '/__hdc_boot_info_start == 0x0800BF00/d' $(G4_DIR)/boot.ld > $(G4_BUILD)/boot_oversize.ld && \
	    $(call G4_BOOT_LINK,$(G4_BUILD)/boot_oversize.elf) -T $(G4_BUILD)/boot_oversize.ld && \
	    $(G4_SIZE) -A $(G4_BUILD)/boot_oversize.elf | awk -v budget=$(G4_BOOT_BYTES) ' \
	        $(G4_SIZE_AWK) \
	        END { printf "STM32G474 bootloader: OVER BUDGET, it needs %d bytes of flash (code+data %d, boot info %d) of the map'"'"'s %d\n", \
	                     flash + info, flash, info, budget; \
	              printf "  (measured on build/stm32g474/boot_oversize.elf, linked into a larger region only to count: not bootable)\n" }'; \
	    exit 1; }

$(G4_BUILD)/drive_%.elf: $(G4_APP_OBJS) $(G4_DIR)/slot_%.ld $(G4_DIR)/sections.ld
	$(ARM_CC) $(ARM_FLAGS) $(G4_LDFLAGS) -T $(G4_DIR)/slot_$*.ld -Wl,-Map,$(G4_BUILD)/drive_$*.map \
	    $(G4_APP_OBJS) -lm -o $@

$(G4_BUILD)/%.bin: $(G4_BUILD)/%.elf
	$(G4_OBJCOPY) -O binary $< $@

$(G4_BUILD)/%.hex: $(G4_BUILD)/%.elf
	$(G4_OBJCOPY) -O ihex $< $@

# ---- size tables against the map -----------------------------------------------------------
# flash = what the image file holds: vectors, code, constants, the .data image (+ the boot
# info block of the bootloader); RAM as before (data + bss in SRAM1+SRAM2, the stack = CCM).
G4_SIZE_AWK := $$1 == ".vectors" || $$1 == ".text" || $$1 == ".ARM.exidx" { flash += $$2 } \
    $$1 == ".data" { flash += $$2; data = $$2 } $$1 == ".boot_info" { info = $$2 } \
    $$1 == ".bss" { bss = $$2 } $$1 == ".stack" { stack = $$2 }

bootloader: $(G4_BOOT_ELF) $(G4_BUILD)/boot.bin $(G4_BUILD)/boot.hex
	@$(G4_SIZE) -A $(G4_BOOT_ELF) | awk -v budget=$(G4_BOOT_BYTES) -v rtot=$(G4_RAM_TOTAL) ' \
	    $(G4_SIZE_AWK) \
	    END { total = flash + info; ram = data + bss + stack; \
	      printf "STM32G474 bootloader %s (%s):\n", "$(G4_BOOT_ELF)", "$(BOOT_VERSION)"; \
	      printf "  region                 address     size    used    free\n"; \
	      printf "  bootloader code+data   0x08000000  %6d  %6d  %6d\n", budget - 256, flash, budget - 256 - flash; \
	      printf "  boot info block        0x0800BF00  %6d  %6d\n", 256, info; \
	      printf "  bootloader total       0x08000000  %6d  %6d  (%.1f %%)\n", budget, total, 100.0 * total / budget; \
	      printf "  RAM %d of %d bytes: data %d + bss %d, stack %d = all of CCM SRAM\n", ram, rtot, data, bss, stack; \
	      if (flash > budget - 256 || ram > rtot) { print "  OVER BUDGET"; exit 1 } }'
	@awk -F'\t' '$$1 ~ /:hdc_g4_boot_main$$/ { printf "  hdc_g4_boot_main() frame %d bytes on that stack (-fstack-usage)\n", $$2 }' \
	    $(G4_BUILD)/obj/$(G4_DIR)/boot_main.su
	@echo "  public keys compiled in ($(BOOT_KEYS_C)):"
	@sed -n '2,3{s/^ \* /    /;s/ \*\/$$//;p}' $(BOOT_KEYS_C)

stm32-image: $(G4_APP_ELFS) $(G4_BUILD)/drive_a.bin $(G4_BUILD)/drive_b.bin
	@for s in a b; do $(G4_SIZE) -A $(G4_BUILD)/drive_$$s.elf | awk -v slot=$$s -v budget=$(G4_SLOT_PAYLOAD) -v rtot=$(G4_RAM_TOTAL) ' \
	    $(G4_SIZE_AWK) \
	    END { ram = data + bss + stack; \
	      base = (slot == "a") ? "0x0800C200" : "0x08040200"; \
	      printf "STM32G474 drive image, slot %s (%s/drive_%s.elf):\n", toupper(slot), "$(G4_BUILD)", slot; \
	      printf "  region                 address     size    used    free\n"; \
	      printf "  slot %s payload         %s  %6d  %6d  %6d  (%.1f %%)\n", toupper(slot), base, budget, flash, budget - flash, 100.0 * flash / budget; \
	      printf "  RAM %d of %d bytes: data %d + bss %d in SRAM1+SRAM2 (98304), stack %d = all of CCM SRAM\n", ram, rtot, data, bss, stack; \
	      if (flash > budget || ram > rtot) { print "  OVER BUDGET"; exit 1 } }' || exit 1; done
	@awk -F'\t' '$$1 ~ /:main$$/ { printf "  main() frame %d bytes on that stack (holds the drive state; -fstack-usage)\n", $$2 }' \
	    $(G4_BUILD)/obj/$(G4_DIR)/main.su

# ---- the signed bundle and the factory image -----------------------------------------------
$(G4_BUNDLE): $(G4_BUILD)/drive_a.bin $(G4_BUILD)/drive_b.bin venv FORCE
	$(VPY) -m host.flash.image sign --payload $(G4_BUILD)/drive_a.bin --payload-b $(G4_BUILD)/drive_b.bin \
	    --hardware-id 0x47340001 --version $(VERSION) --version-string '$(VERSION)+$(G4_GIT)' \
	    --slot both --linked --out $@

# bootloader pages + slot A (header area with installed #1 and confirmed marks, payload);
# the reserved pages, slot B and the parameter store are not in it
$(G4_FACTORY): $(G4_BUILD)/boot.hex $(G4_BUNDLE)
	$(VPY) -c 'import sys; from pathlib import Path; from host.flash import factory, image; \
	    img = factory.image_for_slot(Path(sys.argv[1]), 0); \
	    f = factory.factory_flash(img, slot=0, hardware_id=image.HW_STM32G474_REV1); \
	    b = factory.slot_offset(0); Path(sys.argv[2]).write_bytes(bytes(f[b:b + len(img)]))' \
	    $(G4_BUNDLE) $(G4_BUILD)/factory_slot_a.bin
	$(G4_OBJCOPY) -I binary -O ihex --change-addresses 0x0800C000 $(G4_BUILD)/factory_slot_a.bin \
	    $(G4_BUILD)/factory_slot_a.hex
	grep -v '^:00000001FF' $(G4_BUILD)/boot.hex > $@.new
	cat $(G4_BUILD)/factory_slot_a.hex >> $@.new
	mv $@.new $@

image: stm32-image $(G4_BUNDLE) bootloader $(G4_FACTORY)
	@$(VPY) -m host.flash.image show $(G4_BUNDLE)
	@echo "$(G4_FACTORY): bootloader + slot A, installed and confirmed (make flash programs it)"

-include $(G4_BOOT_OBJS:.o=.d) $(G4_APP_OBJS:.o=.d)

.DEFAULT_GOAL := $(G4B_SAVED_DEFAULT_GOAL)
endif
