# The firmware under AddressSanitizer and UndefinedBehaviorSanitizer (issue 14): the library the
# tests load (libhdc_f32.so, libhdc_f64.so and their cffi declarations) and hdc-drive, built from
# the same sources as `make native` with the sanitizers on, into $(SAN_BUILD); then the tests
# that drive the firmware through cffi run against that build.
#
#   make test-sanitize      build $(SAN_BUILD) and run $(SAN_TESTS) on it
#   make sanitize-native    only build it
#
# Any finding aborts (-fno-sanitize-recover=all): a test process that dies is a failed run.
# Python is not instrumented, so gcc's ASan runtime is preloaded (it must come first) and leak
# detection is off (CPython keeps its own allocations to exit). drivecore takes the library
# directory from HDC_NATIVE_DIR.
#
# Included by the top-level Makefile after its variables (SO_SRCS, LIB_SRCS, LINUX_SRCS,
# FW_HDRS, WARN, FPFLAGS, INCLUDES, BUILD, VPY, the venv target); before the include exists:
#   make -f Makefile -f tests/sanitize/sanitize.mk test-sanitize
ifndef HDC_SANITIZE_MK
HDC_SANITIZE_MK := 1

ifndef SO_SRCS
$(error tests/sanitize/sanitize.mk: include it after the top-level Makefile defines SO_SRCS, LIB_SRCS, LINUX_SRCS, FW_HDRS, WARN, FPFLAGS, INCLUDES, BUILD and VPY)
endif

SAN_SAVED_DEFAULT_GOAL := $(.DEFAULT_GOAL)

SAN_BUILD  := $(BUILD)/sanitize
# this file: a change of the flags below rebuilds
SAN_MK     := tests/sanitize/sanitize.mk
# gcc whatever CC is: the preloaded runtime below is gcc's libasan
SAN_CC     ?= gcc
# tests/sanitize/test_sanitizer_catches.py reads this line: the planted bugs build with it.
# float-cast-overflow on top of the issue's set: gcc's "undefined" leaves it out, and the
# generated encoders convert float to int unchecked (a value out of range is undefined)
SAN_FLAGS  := -fsanitize=address,undefined,float-cast-overflow -fno-sanitize-recover=all -fno-omit-frame-pointer -g -O1
SAN_LIBASAN = $(shell $(SAN_CC) -print-file-name=libasan.so)
# libstdc++ right after it: else ASan's __cxa_throw interceptor finds no real one when a C++
# extension (matplotlib's ft2font, in cantools' subprocesses) throws, and aborts the process
SAN_LIBSTDCXX = $(shell $(SAN_CC) -print-file-name=libstdc++.so)
SAN_ENV     = HDC_NATIVE_DIR=$(SAN_BUILD) LD_PRELOAD="$(SAN_LIBASAN) $(SAN_LIBSTDCXX)" \
              ASAN_OPTIONS=detect_leaks=0 \
              UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
# What loads the library and runs in seconds: the firmware's own tests, the host's and the
# loopback target's (the in-process drive), and the random-frame properties with fewer frames
# (the normal suite runs the full million).
SAN_TESTS  := tests/drive tests/store tests/trace tests/core tests/protocol tests/host \
              tests/target tests/sanitize tests/properties
SAN_PROPERTY_FRAMES ?= 200000

.PHONY: sanitize-native test-sanitize

sanitize-native: $(SAN_BUILD)/libhdc_f32.so $(SAN_BUILD)/libhdc_f64.so $(SAN_BUILD)/hdc_f32.cdef \
                 $(SAN_BUILD)/hdc_f64.cdef $(SAN_BUILD)/hdc-drive

$(SAN_BUILD):
	mkdir -p $@

$(SAN_BUILD)/libhdc_f32.so: $(SO_SRCS) $(FW_HDRS) firmware/ports/linux/flash_file.h $(SAN_MK) | $(SAN_BUILD)
	$(SAN_CC) $(WARN) $(FPFLAGS) $(SAN_FLAGS) -fPIC -shared $(INCLUDES) -Ifirmware/ports/linux \
	    $(SO_SRCS) -o $@ -lm

$(SAN_BUILD)/libhdc_f64.so: $(SO_SRCS) $(FW_HDRS) firmware/ports/linux/flash_file.h $(SAN_MK) | $(SAN_BUILD)
	$(SAN_CC) $(WARN) $(FPFLAGS) $(SAN_FLAGS) -fPIC -shared -DHDC_REAL_DOUBLE=1 $(INCLUDES) \
	    -Ifirmware/ports/linux $(SO_SRCS) -o $@ -lm

# the declarations do not depend on the flags: the native rule's command, into this directory
$(SAN_BUILD)/hdc_f32.cdef: $(FW_HDRS) firmware/ports/linux/flash_file.h | $(SAN_BUILD)
	$(SAN_CC) -E -P -nostdinc -Ifirmware/ports/cffi/cdef_include $(INCLUDES) -Ifirmware/ports/linux \
	    -DHDC_CDEF=1 firmware/ports/cffi/hdc_api.h -o $@

$(SAN_BUILD)/hdc_f64.cdef: $(FW_HDRS) firmware/ports/linux/flash_file.h | $(SAN_BUILD)
	$(SAN_CC) -E -P -nostdinc -Ifirmware/ports/cffi/cdef_include $(INCLUDES) -Ifirmware/ports/linux \
	    -DHDC_CDEF=1 -DHDC_REAL_DOUBLE=1 firmware/ports/cffi/hdc_api.h -o $@

$(SAN_BUILD)/hdc-drive: $(LINUX_SRCS) $(LIB_SRCS) $(FW_HDRS) $(wildcard firmware/ports/linux/*.h) $(SAN_MK) \
                       | $(SAN_BUILD)
	$(SAN_CC) $(WARN) $(FPFLAGS) $(SAN_FLAGS) $(DRIVE_BOOT_CFLAGS) $(INCLUDES) -Ifirmware/ports/linux $(LINUX_SRCS) \
	    $(LIB_SRCS) $(DRIVE_BOOT_INPUTS) -o $@ $(DRIVE_BOOT_LDFLAGS) -lm

test-sanitize: sanitize-native venv
	@test -f "$(SAN_LIBASAN)" || { echo "test-sanitize: $(SAN_CC) has no libasan.so (apt-get install gcc)"; exit 1; }
	$(SAN_ENV) HDC_PROPERTY_FRAMES=$(SAN_PROPERTY_FRAMES) $(VPY) -m pytest -q -p no:cacheprovider $(SAN_TESTS)

.DEFAULT_GOAL := $(SAN_SAVED_DEFAULT_GOAL)
endif
