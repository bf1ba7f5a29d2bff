# The Linux port's side of flashing over CAN (issue 16): hdc-boot (the bootloader as a process),
# the boot core linked into hdc-drive (its UDS, confirm, reset into hdc-boot), a small probe
# image for the power-cut tests, and the signed native images. Included by the top-level
# Makefile after firmware/boot/boot.mk (BOOT_INCLUDES, BOOT_CORE_SRCS, BOOT_HDRS, SODIUM_*).
#
#   make native          also builds build/native/hdc-boot and build/native/boot-probe
#   make native-images   build/native/drive.hdcimg: the stripped hdc-drive, signed with
#                        $(HDC_IMAGE_KEY) or the development key (NOT FOR PRODUCTION), version
#                        NATIVE_VERSION; and the tests' images (build/native/test-images/):
#                        drive and probe at version N and N+1, never-confirming and
#                        exit-at-start variants. Sizes against a slot's payload printed.
#
# hdc-boot's own sources are in firmware/ports/linux/boot/ so that hdc-drive's wildcard
# (LINUX_SRCS, firmware/ports/linux/*.c) never picks them up; the port files both programs
# share (frame pipe, flash file, power cut, boot arguments, socketcan) stay beside drive_main.c.
ifndef HDC_LINUX_BOOT_MK
HDC_LINUX_BOOT_MK := 1

NATIVE_VERSION    ?= 1.0.0
LINUX_BOOT_DIR    := firmware/ports/linux/boot
LINUX_BOOT_OBJDIR := $(NATIVE)/linux-boot
LINUX_PORT_HDRS   := $(wildcard firmware/ports/linux/*.h)
# the port files hdc-boot shares with hdc-drive
LINUX_BOOT_PORT   := firmware/ports/linux/socketcan.c firmware/ports/linux/frame_pipe.c \
                     firmware/ports/linux/flash_file.c firmware/ports/linux/boot_cut.c \
                     firmware/ports/linux/boot_args.c
# only what is called stays in a program: the boot core is linked whole into each
LINUX_BOOT_GC     := -ffunction-sections -fdata-sections
LINUX_BOOT_SODIUM := $(patsubst %.c,$(LINUX_BOOT_OBJDIR)/sodium/%.o,$(notdir $(SODIUM_SRCS)))

$(LINUX_BOOT_OBJDIR)/sodium/%.o: $(SODIUM_HDRS)
	@mkdir -p $(dir $@)
	$(CC) $(SODIUM_CFLAGS) -O2 $(LINUX_BOOT_GC) -c $(filter %/$*.c,$(SODIUM_SRCS)) -o $@

$(LINUX_BOOT_SODIUM): $(SODIUM_SRCS)

# What the top-level hdc-drive rule adds (recursive: its recipe expands them when it runs).
DRIVE_BOOT_CFLAGS  = $(LINUX_BOOT_GC) $(BOOT_INCLUDES)
DRIVE_BOOT_INPUTS  = $(BOOT_CORE_SRCS) $(LINUX_BOOT_SODIUM)
DRIVE_BOOT_LDFLAGS = -Wl,--gc-sections
$(NATIVE)/hdc-drive: $(BOOT_CORE_SRCS) $(BOOT_HDRS) $(LINUX_BOOT_SODIUM)
# the sanitizer build of hdc-drive (tests/sanitize/sanitize.mk) links the same
$(BUILD)/sanitize/hdc-drive: $(BOOT_CORE_SRCS) $(BOOT_HDRS) $(LINUX_BOOT_SODIUM)

native: $(NATIVE)/hdc-boot $(NATIVE)/boot-probe

# hdc-drive's port files include the boot core's headers now; every rule that compiles
# LINUX_SRCS with INCLUDES (make analyze's, tools/misra/misra.mk) needs its directory.
INCLUDES += -Ifirmware/boot

# gcc -fanalyzer over hdc-boot's and the probe's own sources too (misra.mk's pattern rule)
analyze: $(patsubst %.c,$(BUILD)/analyze/f32/%.ok,$(LINUX_BOOT_DIR)/boot_main.c $(LINUX_BOOT_DIR)/probe_app.c)

$(NATIVE)/hdc-boot: $(LINUX_BOOT_DIR)/boot_main.c $(LINUX_BOOT_PORT) $(BOOT_CORE_SRCS) $(BOOT_HDRS) \
                    $(LINUX_PORT_HDRS) $(FW_HDRS) $(LINUX_BOOT_SODIUM) | $(NATIVE)
	$(CC) $(WARN) -O2 $(LINUX_BOOT_GC) $(INCLUDES) -Ifirmware/ports/linux $(BOOT_INCLUDES) \
	    $(LINUX_BOOT_DIR)/boot_main.c $(LINUX_BOOT_PORT) $(BOOT_CORE_SRCS) $(LINUX_BOOT_SODIUM) \
	    -Wl,--gc-sections -o $@

# The probe image of the power-cut matrix: answers UDS like the drive, confirms after a few
# ticks, so a download is a few blocks (tests/boot). Variants: never confirms, exits at start.
PROBE_SRCS := $(LINUX_BOOT_DIR)/probe_app.c $(LINUX_BOOT_PORT) firmware/ports/linux/drive_uds.c \
              $(BOOT_CORE_SRCS) $(LINUX_BOOT_SODIUM)
PROBE_DEPS := $(PROBE_SRCS) $(BOOT_HDRS) $(LINUX_PORT_HDRS) $(FW_HDRS)
PROBE_CC    = $(CC) $(WARN) -Os $(LINUX_BOOT_GC) -fno-asynchronous-unwind-tables -Wl,-z,noseparate-code $(INCLUDES) -Ifirmware/ports/linux $(BOOT_INCLUDES)

$(NATIVE)/boot-probe: $(PROBE_DEPS) | $(NATIVE)
	$(PROBE_CC) $(PROBE_SRCS) -Wl,--gc-sections -o $@

# ------------------------------------------------------------------ signed native images
TEST_IMAGES := $(NATIVE)/test-images
SIGN_IMAGE   = $(VPY) -m host.flash.image sign --hardware-id 0x4C780001 --slot both
# A stripped program; $(2) is a note that makes two builds of the same code differ in their
# payload bytes (and so in their SHA-256), as two releases do.
define strip_payload
	@mkdir -p $(dir $@)
	strip -o $@ $(1)
	printf '%s' '$(2)' > $@.note && objcopy --add-section .note.hdc.version=$@.note $@ && rm -f $@.note
endef

$(NATIVE)/hdc-drive-never-confirm: $(LINUX_SRCS) $(LIB_SRCS) $(FW_HDRS) $(LINUX_PORT_HDRS) \
                                   $(BOOT_CORE_SRCS) $(BOOT_HDRS) $(LINUX_BOOT_SODIUM) | $(NATIVE)
	$(CC) $(WARN) $(FPFLAGS) -O2 -DHDC_BOOT_NEVER_CONFIRM=1 $(DRIVE_BOOT_CFLAGS) $(INCLUDES) \
	    -Ifirmware/ports/linux $(LINUX_SRCS) $(LIB_SRCS) $(DRIVE_BOOT_INPUTS) -o $@ $(DRIVE_BOOT_LDFLAGS) -lm

$(NATIVE)/boot-probe-never-confirm: $(PROBE_DEPS) | $(NATIVE)
	$(PROBE_CC) -DHDC_BOOT_NEVER_CONFIRM=1 $(PROBE_SRCS) -Wl,--gc-sections -o $@

$(NATIVE)/boot-probe-exit: $(PROBE_DEPS) | $(NATIVE)
	$(PROBE_CC) -DHDC_PROBE_EXIT_AT_START=1 $(PROBE_SRCS) -Wl,--gc-sections -o $@

$(LINUX_BOOT_OBJDIR)/drive.bin: $(NATIVE)/hdc-drive
	$(call strip_payload,$<,$(NATIVE_VERSION))
$(TEST_IMAGES)/drive_n.bin: $(NATIVE)/hdc-drive
	$(call strip_payload,$<,1.0.0)
$(TEST_IMAGES)/drive_n1.bin: $(NATIVE)/hdc-drive
	$(call strip_payload,$<,1.1.0)
$(TEST_IMAGES)/drive_n1_never_confirm.bin: $(NATIVE)/hdc-drive-never-confirm
	$(call strip_payload,$<,1.1.0 never confirms)
$(TEST_IMAGES)/probe_n.bin: $(NATIVE)/boot-probe
	$(call strip_payload,$<,1.0.0)
$(TEST_IMAGES)/probe_n1.bin: $(NATIVE)/boot-probe
	$(call strip_payload,$<,1.1.0)
$(TEST_IMAGES)/probe_n1_never_confirm.bin: $(NATIVE)/boot-probe-never-confirm
	$(call strip_payload,$<,1.1.0 never confirms)
$(TEST_IMAGES)/probe_n1_exit.bin: $(NATIVE)/boot-probe-exit
	$(call strip_payload,$<,1.1.0 exits at start)

SIGN_DEPS := $(VENV)/.stamp host/flash/image.py host/flash/keys.py

$(NATIVE)/drive.hdcimg: $(LINUX_BOOT_OBJDIR)/drive.bin $(SIGN_DEPS)
	$(SIGN_IMAGE) --payload $< --version $(NATIVE_VERSION) --out $@
$(TEST_IMAGES)/drive_n.hdcimg: $(TEST_IMAGES)/drive_n.bin $(SIGN_DEPS)
	$(SIGN_IMAGE) --payload $< --version 1.0.0 --version-string 1.0.0+drive --out $@
$(TEST_IMAGES)/drive_n1.hdcimg: $(TEST_IMAGES)/drive_n1.bin $(SIGN_DEPS)
	$(SIGN_IMAGE) --payload $< --version 1.1.0 --version-string 1.1.0+drive --out $@
$(TEST_IMAGES)/drive_n1_never_confirm.hdcimg: $(TEST_IMAGES)/drive_n1_never_confirm.bin $(SIGN_DEPS)
	$(SIGN_IMAGE) --payload $< --version 1.1.0 --version-string 1.1.0+never-confirms --out $@
$(TEST_IMAGES)/probe_n.hdcimg: $(TEST_IMAGES)/probe_n.bin $(SIGN_DEPS)
	$(SIGN_IMAGE) --payload $< --version 1.0.0 --version-string 1.0.0+probe --out $@
$(TEST_IMAGES)/probe_n1.hdcimg: $(TEST_IMAGES)/probe_n1.bin $(SIGN_DEPS)
	$(SIGN_IMAGE) --payload $< --version 1.1.0 --version-string 1.1.0+probe --out $@
$(TEST_IMAGES)/probe_n1_never_confirm.hdcimg: $(TEST_IMAGES)/probe_n1_never_confirm.bin $(SIGN_DEPS)
	$(SIGN_IMAGE) --payload $< --version 1.1.0 --version-string 1.1.0+probe-never-confirms --out $@
$(TEST_IMAGES)/probe_n1_exit.hdcimg: $(TEST_IMAGES)/probe_n1_exit.bin $(SIGN_DEPS)
	$(SIGN_IMAGE) --payload $< --version 1.1.0 --version-string 1.1.0+probe-exits --out $@

NATIVE_TEST_IMAGES := $(addprefix $(TEST_IMAGES)/,drive_n.hdcimg drive_n1.hdcimg \
    drive_n1_never_confirm.hdcimg probe_n.hdcimg probe_n1.hdcimg probe_n1_never_confirm.hdcimg \
    probe_n1_exit.hdcimg)

# the largest payload a slot takes, from the flash map itself (firmware/boot/boot_map.h)
PAYLOAD_MAX := $(shell printf '%d' $$(sed -n 's/.*HDC_BOOT_PAYLOAD_MAX = \(0x[0-9A-Fa-f]*\).*/\1/p' firmware/boot/boot_map.h))

.PHONY: native-images
native-images: $(NATIVE)/drive.hdcimg $(NATIVE_TEST_IMAGES)
	@echo "Native images (a slot's payload is at most $(PAYLOAD_MAX) B, firmware/boot/boot_map.h):"
	@for f in $(LINUX_BOOT_OBJDIR)/drive.bin $(patsubst %.hdcimg,%.bin,$(NATIVE_TEST_IMAGES)); do \
	    n=$$(stat -c %s $$f); awk -v f=$$f -v n=$$n -v m=$(PAYLOAD_MAX) 'BEGIN { printf "  %-52s %7d B  %5.1f %%\n", f, n, 100 * n / m }'; \
	    test $$n -le $(PAYLOAD_MAX) || { echo "$$f does not fit a slot"; exit 1; }; done

# the process-level tests of tests/boot, and tests/vcan/test_vcan_flash.py, flash these
test hil-vcan: native-images

endif
