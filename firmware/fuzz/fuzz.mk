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
#                               drive.c, param_service.c and param_store.c (goal >= 90 %)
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
FUZZ_HARNESSES   := drive_rx param_service param_store unpack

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

# One object per source and build kind (san, cov), named by the file's name: the firmware's
# file names are unique, and a planted copy gets a name of its own.
define fuzz_object_rule
$(FUZZ_OBJ)/$(1)/$(notdir $(2:.c=.o)): $(2) $(FUZZ_HDRS)
	@mkdir -p $$(dir $$@)
	$(FUZZ_CC) $(FUZZ_CFLAGS) $(3) -c $(2) -o $$@
endef
$(foreach s,$(FUZZ_ALL_SRCS) $(patsubst %,$(FUZZ_DIR)/fuzz_%.c,$(FUZZ_HARNESSES)),\
  $(eval $(call fuzz_object_rule,san,$(s),$(FUZZ_SANITIZE))) \
  $(eval $(call fuzz_object_rule,cov,$(s),$(FUZZ_COVERAGE))))

$(FUZZ_BUILD)/fuzz_%: $(FUZZ_OBJ)/san/fuzz_%.o $(call fuzz_objs,san)
	@mkdir -p $(dir $@)
	$(FUZZ_CC) $(FUZZ_SANITIZE) $^ -o $@ -lm

$(FUZZ_BUILD)/cov/fuzz_%: $(FUZZ_OBJ)/cov/fuzz_%.o $(call fuzz_objs,cov)
	@mkdir -p $(dir $@)
	$(FUZZ_CC) $(FUZZ_COVERAGE) $^ -o $@ -lm

FUZZ_BINS        := $(patsubst %,$(FUZZ_BUILD)/fuzz_%,$(FUZZ_HARNESSES))
FUZZ_COV_BINS    := $(patsubst %,$(FUZZ_BUILD)/cov/fuzz_%,$(FUZZ_HARNESSES))
FUZZ_RUN         := $(FUZZ_PY) $(FUZZ_DIR)/run_fuzzers.py --build $(FUZZ_BUILD) --seeds $(FUZZ_DIR)/corpus

.PHONY: fuzz fuzz-ci fuzz-merge fuzz-coverage fuzz-build fuzz-lib-srcs
.SECONDARY: $(FUZZ_BINS) $(FUZZ_COV_BINS)

fuzz-build: $(FUZZ_BINS)

# the library's sources, for tests/fuzz (which swaps one for a copy with a planted bug)
fuzz-lib-srcs:
	@echo $(FUZZ_LIB_SRCS)

FUZZ_REPORT      := firmware/drive/drive.c firmware/drive/param_service.c firmware/store/param_store.c

fuzz: $(FUZZ_BINS) $(FUZZ_COV_BINS)
	$(FUZZ_RUN) run --total-seconds $(FUZZ_SECONDS) $(FUZZ_HARNESSES)
	$(FUZZ_RUN) coverage $(FUZZ_HARNESSES) --report $(FUZZ_REPORT)

fuzz-ci: $(FUZZ_BINS)
	$(FUZZ_RUN) run --seconds-each $(FUZZ_CI_SECONDS) $(FUZZ_HARNESSES)

fuzz-merge: $(FUZZ_BINS)
	$(FUZZ_RUN) merge $(FUZZ_HARNESSES)

fuzz-coverage: $(FUZZ_COV_BINS)
	$(FUZZ_RUN) coverage $(FUZZ_HARNESSES) --report $(FUZZ_REPORT)
