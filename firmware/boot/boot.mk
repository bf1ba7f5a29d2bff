# The portable bootloader core (firmware/boot) and the vendored libsodium subset it verifies
# with (third_party/libsodium): objects, the cffi library build/native/libhdc_boot.so with its
# cdef, and a Cortex-M4 build of the same sources (sizes printed). Included by the top-level
# Makefile after its variables (CC, ARM_CC, WARN, FPFLAGS, INCLUDES, ARM_FLAGS, BUILD, NATIVE).
#
# What the ports use (C: firmware/ports/linux/boot.mk, D: firmware/ports/stm32g474/boot.mk):
#   BOOT_INCLUDES      include flags of the core (and of libsodium, for sodium_glue.c)
#   BOOT_CORE_SRCS     the core's sources: every firmware/boot/*.c + the public-key file
#   BOOT_KEYS_C        the public-key file: the committed dev keys, or BOOT_KEYS=DIR's
#   SODIUM_SRCS        the vendored libsodium sources
#   SODIUM_CFLAGS      their flags: libsodium does not build warning-free under WARN
#                      (-Wshadow, -Wcast-qual, unused static inlines of its headers), so it
#                      gets its own set, still warnings-as-errors
#
#   make boot-core-arm   the core + libsodium with arm-none-eabi-gcc -mcpu=cortex-m4, warning-
#                        free, sizes per object (no link: the bootloader image is D's)
#   make boot-keys       regenerate firmware/boot/generated/boot_keys.c from tools/keys/dev
#   BOOT_KEYS=DIR        build with DIR's public keys (generated under build/, the committed
#                        dev-key file is left alone)
ifndef HDC_BOOT_MK
HDC_BOOT_MK := 1

BOOT_INCLUDES := -Ifirmware/boot -Ithird_party/libsodium/include/sodium
SODIUM_DIR    := third_party/libsodium
SODIUM_SRCS   := $(SODIUM_DIR)/crypto_sign/ed25519/ref10/open.c \
                 $(SODIUM_DIR)/crypto_sign/ed25519/ref10/sign.c \
                 $(SODIUM_DIR)/crypto_core/ed25519/ref10/ed25519_ref10.c \
                 $(SODIUM_DIR)/crypto_hash/sha512/cp/hash_sha512_cp.c \
                 $(SODIUM_DIR)/crypto_hash/sha256/cp/hash_sha256_cp.c \
                 $(SODIUM_DIR)/crypto_verify/verify.c
SODIUM_HDRS   := $(shell find $(SODIUM_DIR) -name '*.h' 2>/dev/null)
# CONFIGURED=1 stands for libsodium's configure step (these files need no config.h); no
# HAVE_TI_MODE and no NATIVE_LITTLE_ENDIAN: both ports run the same portable code.
SODIUM_CFLAGS := -std=c99 -pedantic -Wall -Wextra -Werror -Wno-unused-function -Wvla -Wundef \
                 -Wstrict-prototypes -DCONFIGURED=1 -I$(SODIUM_DIR)/include/sodium

ifdef BOOT_KEYS
BOOT_KEYS_C   := $(BUILD)/boot_keys/boot_keys.c
$(BOOT_KEYS_C): boot-keys-force $(VENV)/.stamp
	@mkdir -p $(dir $@)
	$(VPY) -m host.flash.keys c-source $(BOOT_KEYS) --out $@
else
BOOT_KEYS_C   := firmware/boot/generated/boot_keys.c
endif

# Which key set the key object was compiled with: switching BOOT_KEYS (or back to the dev keys)
# recompiles it, whatever the files' times.
BOOT_KEYS_ID  := $(BUILD)/boot-keys.id
BOOT_KEYS_SET := $(if $(BOOT_KEYS),$(abspath $(BOOT_KEYS)),tools/keys/dev)
$(shell mkdir -p $(BUILD) && (echo '$(BOOT_KEYS_SET)' | cmp -s - $(BOOT_KEYS_ID) || echo '$(BOOT_KEYS_SET)' > $(BOOT_KEYS_ID)))

BOOT_CORE_SRCS := $(sort $(wildcard firmware/boot/*.c)) $(BOOT_KEYS_C)
BOOT_HDRS      := $(sort $(wildcard firmware/boot/*.h)) firmware/store/flash.h firmware/store/ram_flash.h
BOOT_SO_SRCS   := $(BOOT_CORE_SRCS) firmware/store/ram_flash.c

BOOT_OBJDIR    := $(BUILD)/boot-native
BOOT_SO_OBJS   := $(patsubst %.c,$(BOOT_OBJDIR)/%.o,$(notdir $(BOOT_SO_SRCS)))
SODIUM_SO_OBJS := $(patsubst %.c,$(BOOT_OBJDIR)/sodium/%.o,$(notdir $(SODIUM_SRCS)))

.PHONY: boot-core-arm boot-keys boot-keys-force

native: $(NATIVE)/libhdc_boot.so $(NATIVE)/hdc_boot.cdef

vpath %.c $(sort $(dir $(BOOT_SO_SRCS)))

$(BOOT_OBJDIR)/%.o: %.c $(BOOT_HDRS)
	@mkdir -p $(dir $@)
	$(CC) $(WARN) -O2 -fPIC $(INCLUDES) $(BOOT_INCLUDES) -c $< -o $@

$(BOOT_OBJDIR)/sodium/%.o: $(SODIUM_HDRS)
	@mkdir -p $(dir $@)
	$(CC) $(SODIUM_CFLAGS) -O2 -fPIC -c $(filter %/$*.c,$(SODIUM_SRCS)) -o $@

$(SODIUM_SO_OBJS): $(SODIUM_SRCS)

# The cffi library: the whole core (A's and B's modules), libsodium and the RAM medium;
# --no-undefined so a missing libsodium helper fails here, not at dlopen.
$(NATIVE)/libhdc_boot.so: $(BOOT_SO_OBJS) $(SODIUM_SO_OBJS) | $(NATIVE)
	$(CC) -shared -Wl,--no-undefined $^ -o $@

$(NATIVE)/hdc_boot.cdef: $(BOOT_HDRS) | $(NATIVE)
	$(CC) -E -P -nostdinc -Ifirmware/ports/cffi/cdef_include -Ifirmware/store $(BOOT_INCLUDES) -DHDC_CDEF=1 \
	    firmware/boot/boot_cdef.h -o $@

# Cortex-M4: the same sources with the target's flags; sizes per object.
BOOT_ARMDIR      := $(BUILD)/boot-arm
BOOT_ARM_OBJS    := $(patsubst %.c,$(BOOT_ARMDIR)/%.o,$(notdir $(BOOT_CORE_SRCS)))
SODIUM_ARM_OBJS  := $(patsubst %.c,$(BOOT_ARMDIR)/sodium/%.o,$(notdir $(SODIUM_SRCS)))

$(BOOT_ARMDIR)/%.o: %.c $(BOOT_HDRS)
	@mkdir -p $(dir $@)
	$(ARM_CC) $(WARN) $(ARM_FLAGS) $(INCLUDES) $(BOOT_INCLUDES) -c $< -o $@

$(BOOT_ARMDIR)/sodium/%.o: $(SODIUM_HDRS)
	@mkdir -p $(dir $@)
	$(ARM_CC) $(SODIUM_CFLAGS) $(ARM_FLAGS) -Os -c $(filter %/$*.c,$(SODIUM_SRCS)) -o $@

$(SODIUM_ARM_OBJS): $(SODIUM_SRCS)

$(BOOT_OBJDIR)/boot_keys.o $(BOOT_ARMDIR)/boot_keys.o: $(BOOT_KEYS_ID)

boot-core-arm: $(BOOT_ARM_OBJS) $(SODIUM_ARM_OBJS)
	@echo "Bootloader core, Cortex-M4 (-O2), text/data/bss per object (before --gc-sections):"
	@$(ARM_SIZE) -t $(BOOT_ARM_OBJS)
	@echo "Vendored libsodium subset, Cortex-M4 (-Os; the link drops the signing code):"
	@$(ARM_SIZE) -t $(SODIUM_ARM_OBJS)

boot-keys: $(VENV)/.stamp
	$(VPY) -m host.flash.keys c-source tools/keys/dev --out firmware/boot/generated/boot_keys.c

endif
