# Static checks of the firmware: the MISRA C:2012 gate and gcc's static analyzer.
#
#   make misra            cppcheck's misra addon over the product firmware (tools/misra/misra_gate.py):
#                         fails on any finding that tools/misra/deviations.toml does not deviate
#                         and tools/misra/baseline.txt does not hold (needs cppcheck: Debian's
#                         package, 2.10 on Debian 12, brings the addon)
#   make misra-baseline   rewrite tools/misra/baseline.txt from today's findings, after a clean-up
#                         of a file it lists (review the diff: it must only shrink)
#   make analyze          gcc -fanalyzer, warnings as errors (the Makefile's WARN), over the sources
#                         and includes of the native build (float32 and double) and, with
#                         arm-none-eabi-gcc, of the STM32G474 image
#
# Included by the top-level Makefile after its variables (it uses CC, ARM_CC, WARN, FPFLAGS,
# INCLUDES, ARM_FLAGS, LIB_SRCS, LINUX_SRCS, FW_HDRS, BUILD, PYTHON); before the include exists:
#   make -f Makefile -f tools/misra/misra.mk misra analyze
ifndef HDC_MISRA_MK
HDC_MISRA_MK := 1

ifndef LIB_SRCS
$(error tools/misra/misra.mk: include it after the top-level Makefile defines LIB_SRCS, LINUX_SRCS, WARN, FPFLAGS, INCLUDES, CC, ARM_CC, ARM_FLAGS, BUILD and PYTHON)
endif

MISRA_SAVED_DEFAULT_GOAL := $(.DEFAULT_GOAL)

MISRA_GATE  := tools/misra/misra_gate.py
MISRA_JOBS  ?= 1

.PHONY: misra misra-baseline analyze

# Only the standard library: the system python3 (3.11 on Debian 12) will do, no venv needed.
misra:
	$(PYTHON) $(MISRA_GATE) --jobs $(MISRA_JOBS)

misra-baseline:
	$(PYTHON) $(MISRA_GATE) --jobs $(MISRA_JOBS) --update-baseline

# One stamp per source and configuration, so `make -j analyze` runs them side by side. The
# analyzer needs the middle end: each file is compiled (-c), the object thrown away.
ANALYZE_DIR     := $(BUILD)/analyze
ANALYZE_FLAGS   := -fanalyzer
ANALYZE_G4_DIR  := firmware/ports/stm32g474
ANALYZE_G4_SRCS := $(sort $(wildcard $(ANALYZE_G4_DIR)/*.c))
ANALYZE_G4_DEFS := -DHDC_G4_CYCLE_MASTER=0 -DHDC_G4_HSE_HZ=24000000UL
ANALYZE_F32     := $(patsubst %.c,$(ANALYZE_DIR)/f32/%.ok,$(LIB_SRCS) $(LINUX_SRCS))
ANALYZE_F64     := $(patsubst %.c,$(ANALYZE_DIR)/f64/%.ok,$(LIB_SRCS) firmware/ports/linux/flash_file.c)
ANALYZE_G4      := $(patsubst %.c,$(ANALYZE_DIR)/g4/%.ok,$(LIB_SRCS) $(ANALYZE_G4_SRCS))

analyze: $(ANALYZE_F32) $(ANALYZE_F64) $(ANALYZE_G4)
	@echo "gcc -fanalyzer: no findings in $(words $(ANALYZE_F32) $(ANALYZE_F64) $(ANALYZE_G4)) compilations (native float32 and double, STM32G474 image)"

$(ANALYZE_DIR)/f32/%.ok: %.c $(FW_HDRS) $(wildcard firmware/ports/linux/*.h)
	@mkdir -p $(dir $@)
	$(CC) $(WARN) $(FPFLAGS) -O2 $(ANALYZE_FLAGS) $(INCLUDES) -Ifirmware/ports/linux -c $< -o /dev/null
	@touch $@

$(ANALYZE_DIR)/f64/%.ok: %.c $(FW_HDRS) $(wildcard firmware/ports/linux/*.h)
	@mkdir -p $(dir $@)
	$(CC) $(WARN) $(FPFLAGS) -O2 $(ANALYZE_FLAGS) -DHDC_REAL_DOUBLE=1 $(INCLUDES) -Ifirmware/ports/linux -c $< -o /dev/null
	@touch $@

$(ANALYZE_DIR)/g4/%.ok: %.c $(FW_HDRS) $(wildcard $(ANALYZE_G4_DIR)/*.h)
	@mkdir -p $(dir $@)
	$(ARM_CC) $(WARN) $(FPFLAGS) $(ARM_FLAGS) $(ANALYZE_FLAGS) $(INCLUDES) -I$(ANALYZE_G4_DIR) $(ANALYZE_G4_DEFS) -c $< -o /dev/null
	@touch $@

.DEFAULT_GOAL := $(MISRA_SAVED_DEFAULT_GOAL)
endif
