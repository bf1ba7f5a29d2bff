# libFuzzer harnesses of the firmware on the host build (issue 14): clang, ASan, UBSan.
#
#   make fuzz FUZZ_SECONDS=600  build, run every harness for FUZZ_SECONDS / 4 s (the budget is
#                               split evenly), print executions per harness and in total; new
#                               corpus entries go to build/fuzz/corpus/<harness>/, findings
#                               (crash inputs) to build/fuzz/findings/<harness>/, and any
#                               finding fails the target; then the line coverage (as
#                               fuzz-coverage)
#   make fuzz-ci                the same, each harness FUZZ_CI_SECONDS (20) s: for .ci/run
#   make fuzz-merge             new corpus entries that add coverage into the committed seeds
#                               (firmware/fuzz/corpus/<harness>/): the only target that
#                               writes there
#   make fuzz-coverage          a coverage build (-fprofile-instr-generate -fcoverage-mapping)
#                               replays the committed and the kept corpus; line coverage of
#                               drive.c, param_service.c and param_store.c (goal >= 90 %), and
#                               of the bootloader's UDS server, ISO-TP, profile and download
#
# fuzz_uds_server (issue 16) links the bootloader core (firmware/boot) instead of the drive's
# library: FUZZ_BOOT_SRCS, compiled like the rest, and the vendored libsodium subset compiled
# without instrumentation (vetted third-party code: the harness fuzzes ours, and Ed25519
# verifies are most of a run's time).
#
# Included from the top-level Makefile, or used alone (make -f firmware/fuzz/fuzz.mk ...):
# it needs nothing from the includer. Debian: clang libclang-rt-14-dev llvm.

FUZZ_CC          ?= clang
FUZZ_PY          ?= python3
FUZZ_BUILD       ?= build/fuzz
FUZZ_OBJ         ?= $(FUZZ_BUILD)/obj
FUZZ_SECONDS     ?= 120
FUZZ_CI_SECONDS  ?= 20
FUZZ_DIR         := firmware/fuzz
FUZZ_DRIVE_HARNESSES := drive_rx param_service param_store unpack
FUZZ_HARNESSES   := $(FUZZ_DRIVE_HARNESSES) uds_server

FUZZ_INCLUDES    := -Ifirmware/core/include -Ifirmware/protocol -Ifirmware/protocol/generated \
                    -Ifirmware/drive -Ifirmware/drive/generated -Ifirmware/store -I$(FUZZ_DIR)
# The firmware library as the other builds take it; a tooling test swaps single files for
# copies with a planted bug (tests/fuzz).
FUZZ_LIB_SRCS    ?= $(sort $(wildcard firmware/core/src/*.c firmware/protocol/*.c \
                      firmware/protocol/generated/*.c firmware/drive/*.c \
                      firmware/drive/generated/*.c firmware/store/*.c))
FUZZ_BENCH_SRCS  := $(FUZZ_DIR)/host_side.c $(FUZZ_DIR)/safety_monitor.c $(FUZZ_DIR)/drive_bench.c
FUZZ_HDRS        := $(sort $(wildcard firmware/core/include/hdc/*.h firmware/protocol/*.h \
                      firmware/protocol/generated/*.h firmware/drive/*.h \
                      firmware/drive/generated/*.h firmware/store/*.h $(FUZZ_DIR)/*.h))

# -ffp-contract=off as in every other build: the same rounding as the target's
FUZZ_CFLAGS      := -std=c99 -Wall -Wextra -Werror -g -O1 -fno-omit-frame-pointer \
                    -ffp-contract=off -fno-math-errno $(FUZZ_INCLUDES)
FUZZ_SANITIZE    := -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all
FUZZ_COVERAGE    := -fsanitize=fuzzer -fprofile-instr-generate -fcoverage-mapping

FUZZ_ALL_SRCS    := $(FUZZ_LIB_SRCS) $(FUZZ_BENCH_SRCS)
fuzz_objs         = $(foreach s,$(FUZZ_ALL_SRCS),$(FUZZ_OBJ)/$(1)/$(notdir $(s:.c=.o)))

# The bootloader's harness: the core (a tooling test swaps single files, as above), the
# monitor, the RAM medium of the store, and libsodium.
FUZZ_BOOT_SRCS   ?= $(sort $(wildcard firmware/boot/*.c)) firmware/boot/generated/boot_keys.c
FUZZ_BOOT_BENCH  := $(FUZZ_DIR)/uds_monitor.c
FUZZ_SODIUM_DIR  := third_party/libsodium
FUZZ_SODIUM_SRCS := $(FUZZ_SODIUM_DIR)/crypto_sign/ed25519/ref10/open.c \
                    $(FUZZ_SODIUM_DIR)/crypto_sign/ed25519/ref10/sign.c \
                    $(FUZZ_SODIUM_DIR)/crypto_core/ed25519/ref10/ed25519_ref10.c \
                    $(FUZZ_SODIUM_DIR)/crypto_hash/sha512/cp/hash_sha512_cp.c \
                    $(FUZZ_SODIUM_DIR)/crypto_hash/sha256/cp/hash_sha256_cp.c \
                    $(FUZZ_SODIUM_DIR)/crypto_verify/verify.c
FUZZ_BOOT_INCLUDES := -Ifirmware/boot -I$(FUZZ_SODIUM_DIR)/include/sodium
FUZZ_BOOT_HDRS   := $(sort $(wildcard firmware/boot/*.h))
# as boot.mk builds it (CONFIGURED=1: no config.h), at -O2, no sanitizer or coverage
FUZZ_SODIUM_CFLAGS := -std=c99 -O2 -Wall -Wextra -Werror -Wno-unused-function -DCONFIGURED=1 \
                      -I$(FUZZ_SODIUM_DIR)/include/sodium
FUZZ_SODIUM_OBJS := $(patsubst %.c,$(FUZZ_OBJ)/sodium/%.o,$(notdir $(FUZZ_SODIUM_SRCS)))
fuzz_boot_objs    = $(foreach s,$(FUZZ_BOOT_SRCS) $(FUZZ_BOOT_BENCH) firmware/store/ram_flash.c,\
                      $(FUZZ_OBJ)/$(1)/$(notdir $(s:.c=.o))) $(FUZZ_SODIUM_OBJS)

# One object per source and build kind (san, cov), named by the file's name: the firmware's
# file names are unique, and a planted copy gets a name of its own.
define fuzz_object_rule
$(FUZZ_OBJ)/$(1)/$(notdir $(2:.c=.o)): $(2) $(FUZZ_HDRS) $(4)
	@mkdir -p $$(dir $$@)
	$(FUZZ_CC) $(FUZZ_CFLAGS) $(3) -c $(2) -o $$@
endef
$(foreach s,$(FUZZ_ALL_SRCS) $(patsubst %,$(FUZZ_DIR)/fuzz_%.c,$(FUZZ_DRIVE_HARNESSES)),\
  $(eval $(call fuzz_object_rule,san,$(s),$(FUZZ_SANITIZE))) \
  $(eval $(call fuzz_object_rule,cov,$(s),$(FUZZ_COVERAGE))))
$(foreach s,$(FUZZ_BOOT_SRCS) $(FUZZ_BOOT_BENCH) $(FUZZ_DIR)/fuzz_uds_server.c,\
  $(eval $(call fuzz_object_rule,san,$(s),$(FUZZ_SANITIZE) $(FUZZ_BOOT_INCLUDES),$(FUZZ_BOOT_HDRS))) \
  $(eval $(call fuzz_object_rule,cov,$(s),$(FUZZ_COVERAGE) $(FUZZ_BOOT_INCLUDES),$(FUZZ_BOOT_HDRS))))

define fuzz_sodium_rule
$(FUZZ_OBJ)/sodium/$(notdir $(1:.c=.o)): $(1)
	@mkdir -p $$(dir $$@)
	$(FUZZ_CC) $(FUZZ_SODIUM_CFLAGS) -c $(1) -o $$@
endef
$(foreach s,$(FUZZ_SODIUM_SRCS),$(eval $(call fuzz_sodium_rule,$(s))))

$(FUZZ_BUILD)/fuzz_%: $(FUZZ_OBJ)/san/fuzz_%.o $(call fuzz_objs,san)
	@mkdir -p $(dir $@)
	$(FUZZ_CC) $(FUZZ_SANITIZE) $^ -o $@ -lm

$(FUZZ_BUILD)/cov/fuzz_%: $(FUZZ_OBJ)/cov/fuzz_%.o $(call fuzz_objs,cov)
	@mkdir -p $(dir $@)
	$(FUZZ_CC) $(FUZZ_COVERAGE) $^ -o $@ -lm

$(FUZZ_BUILD)/fuzz_uds_server: $(FUZZ_OBJ)/san/fuzz_uds_server.o $(call fuzz_boot_objs,san)
	@mkdir -p $(dir $@)
	$(FUZZ_CC) $(FUZZ_SANITIZE) $^ -o $@

$(FUZZ_BUILD)/cov/fuzz_uds_server: $(FUZZ_OBJ)/cov/fuzz_uds_server.o $(call fuzz_boot_objs,cov)
	@mkdir -p $(dir $@)
	$(FUZZ_CC) $(FUZZ_COVERAGE) $^ -o $@

FUZZ_BINS        := $(patsubst %,$(FUZZ_BUILD)/fuzz_%,$(FUZZ_HARNESSES))
FUZZ_COV_BINS    := $(patsubst %,$(FUZZ_BUILD)/cov/fuzz_%,$(FUZZ_HARNESSES))
FUZZ_RUN         := $(FUZZ_PY) $(FUZZ_DIR)/run_fuzzers.py --build $(FUZZ_BUILD) --seeds $(FUZZ_DIR)/corpus

.PHONY: fuzz fuzz-ci fuzz-merge fuzz-coverage fuzz-build fuzz-lib-srcs fuzz-boot-srcs
.SECONDARY: $(FUZZ_BINS) $(FUZZ_COV_BINS)

fuzz-build: $(FUZZ_BINS)

# the library's sources, for tests/fuzz (which swaps one for a copy with a planted bug)
fuzz-lib-srcs:
	@echo $(FUZZ_LIB_SRCS)

# the same for the bootloader's harness
fuzz-boot-srcs:
	@echo $(FUZZ_BOOT_SRCS)

FUZZ_REPORT      := firmware/drive/drive.c firmware/drive/param_service.c firmware/store/param_store.c \
                    firmware/boot/uds_server.c firmware/boot/isotp.c firmware/boot/boot_uds.c \
                    firmware/boot/boot_update.c

fuzz: $(FUZZ_BINS) $(FUZZ_COV_BINS)
	$(FUZZ_RUN) run --total-seconds $(FUZZ_SECONDS) $(FUZZ_HARNESSES)
	$(FUZZ_RUN) coverage $(FUZZ_HARNESSES) --report $(FUZZ_REPORT)

fuzz-ci: $(FUZZ_BINS)
	$(FUZZ_RUN) run --seconds-each $(FUZZ_CI_SECONDS) $(FUZZ_HARNESSES)

fuzz-merge: $(FUZZ_BINS)
	$(FUZZ_RUN) merge $(FUZZ_HARNESSES)

fuzz-coverage: $(FUZZ_COV_BINS)
	$(FUZZ_RUN) coverage $(FUZZ_HARNESSES) --report $(FUZZ_REPORT)
