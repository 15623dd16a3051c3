# firmware/proto: the wmr wire codec, self-contained (plain C99, no heap, no globals beyond const
# tables). Generated sources come from protocol/wmr.toml via tools/protogen.py.
#
#   make test                 unit tests under ASan/UBSan, -Werror builds with gcc and
#                             arm-none-eabi-gcc, cppcheck
#   make driver               the pytest driver (ASan/UBSan) at $(BUILD)/proto_driver
#   make fuzz FUZZ_SECONDS=N  libFuzzer run of the decoder for N seconds (clang)
#   make ber / residual       error-injection tools ($(BUILD)/ber_test, $(BUILD)/crc_residual)
#   make lib                  the codec objects for the host (gcc, -O2)

BUILD ?= $(CURDIR)/../build/proto
# the tools (CC_NATIVE, CC_ARM, CLANG, CPPCHECK) and the shared flags, as the firmware build has them
include ../config.mk
include ../flags.mk

WMR_PROTO_DIR :=
include sources.mk
SRCS := $(WMR_PROTO_SRCS)
TEST_SRCS := $(SRCS) wmr_reflect.c
HDRS := $(wildcard *.h) $(wildcard tests/*.h)
WARN := -std=c99 -pedantic $(WARNINGS) -Wno-sign-conversion
ARM_FLAGS := $(ARCH_FLAGS) $(WARN) -Os -ffunction-sections -fdata-sections

.PHONY: all test unit arm cppcheck driver fuzz ber residual lib clean

all: test

$(BUILD):
	mkdir -p $@

# the one C check harness, shared with the core, app and crypto tests
CHECK_DIR := ../tests

$(BUILD)/test_units: tests/test_units.c $(CHECK_DIR)/check.c $(CHECK_DIR)/check.h $(TEST_SRCS) $(HDRS) | $(BUILD)
	$(CC_NATIVE) $(WARN) $(SANITIZER_FLAGS) -g -O1 -I. -I$(CHECK_DIR) -o $@ tests/test_units.c $(CHECK_DIR)/check.c $(SRCS) -lm

$(BUILD)/proto_driver: tests/proto_driver.c $(TEST_SRCS) $(HDRS) | $(BUILD)
	$(CC_NATIVE) -std=c99 -Wall -Wextra -Werror $(SANITIZER_FLAGS) -g -O1 -I. -o $@ tests/proto_driver.c $(TEST_SRCS)

$(BUILD)/ber_test: tests/ber_test.c $(SRCS) $(HDRS) | $(BUILD)
	$(CC_NATIVE) -std=c99 -Wall -Wextra -Werror -O2 -I. -o $@ tests/ber_test.c $(SRCS) -lm

$(BUILD)/crc_residual: tests/crc_residual.c $(SRCS) $(HDRS) | $(BUILD)
	$(CC_NATIVE) -std=c99 -Wall -Wextra -Werror -O2 -I. -o $@ tests/crc_residual.c $(SRCS)

$(BUILD)/fuzz_decoder: tests/fuzz_decoder.c $(SRCS) $(HDRS) | $(BUILD)
	@test -n "$(CLANG)" || { echo "fuzz: clang not found"; exit 1; }
	$(CLANG) $(FUZZER_FLAGS) -I. -o $@ tests/fuzz_decoder.c $(SRCS)

unit: $(BUILD)/test_units
	$(BUILD)/test_units

# the firmware target: every codec source must build warning-free for the Cortex-M4
# (a missing compiler or checker fails the target: tools/bootstrap installs both)
arm: | $(BUILD)
	@for f in $(TEST_SRCS); do $(CC_ARM) $(ARM_FLAGS) -c $$f -o $(BUILD)/$${f%.c}.arm.o || exit 1; done
	@echo "arm-none-eabi-gcc: all codec sources build with -Werror"

cppcheck:
	@$(CPPCHECK) $(CPPCHECK_FLAGS) -I. $(TEST_SRCS) && echo "cppcheck: clean"

test: unit arm cppcheck

driver: $(BUILD)/proto_driver
ber: $(BUILD)/ber_test
residual: $(BUILD)/crc_residual

fuzz: $(BUILD)/fuzz_decoder
	mkdir -p $(BUILD)/fuzz_corpus
	$(BUILD)/fuzz_decoder -max_total_time=$(FUZZ_SECONDS) -max_len=1024 -print_final_stats=1 \
	    $(BUILD)/fuzz_corpus $(CURDIR)/../../protocol/vectors/corpus

lib: | $(BUILD)
	for f in $(SRCS); do $(CC_NATIVE) $(WARN) -O2 -I. -c $$f -o $(BUILD)/$${f%.c}.o || exit 1; done

clean:
	rm -rf $(BUILD)
