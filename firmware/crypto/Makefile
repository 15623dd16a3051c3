# firmware/crypto: the MAC and verifier of the signed link (docs/security.md), plain C99, no
# heap. The firmware build compiles crypto/*.c into every image (firmware/Makefile).
#
#   make test                 unit tests under ASan/UBSan, -Werror builds with gcc and
#                             arm-none-eabi-gcc, cppcheck
#   make driver               the pytest driver (ASan/UBSan) at $(BUILD)/crypto_driver
#   make forge                $(BUILD)/forge_test N SEED: forged and replayed frames at volume
#   make fuzz FUZZ_SECONDS=N  libFuzzer run of the verifier and BLAKE2s for N seconds (clang)

BUILD ?= $(CURDIR)/../build/crypto
# the tools (CC_NATIVE, CC_ARM, CLANG, CPPCHECK) and the shared flags, as the firmware build has them
include ../config.mk
include ../flags.mk

# the firmware build's CRYPTO_SRC (every crypto/*.c), and the record the key block is stored in
SRCS := $(sort $(wildcard *.c)) ../core/param_record.c
HDRS := $(wildcard *.h) $(wildcard tests/*.h)
INC := -I. -I../core -I../tests -I../app
WARN := -std=c99 -pedantic $(WARNINGS)
ARM_FLAGS := $(ARCH_FLAGS) -O2 -ffunction-sections -fdata-sections

.PHONY: all test unit arm cppcheck driver forge fuzz clean

all: test

$(BUILD):
	mkdir -p $@

SHA256_BASELINE := ../app/signbench/sha256_ref.c

$(BUILD)/test_crypto: tests/test_crypto.c ../tests/check.c $(SHA256_BASELINE) $(SRCS) $(HDRS) | $(BUILD)
	$(CC_NATIVE) $(WARN) $(SANITIZER_FLAGS) -g -O1 $(INC) -o $@ tests/test_crypto.c ../tests/check.c $(SHA256_BASELINE) $(SRCS) -lm

$(BUILD)/crypto_driver: tests/crypto_driver.c $(SRCS) $(HDRS) | $(BUILD)
	$(CC_NATIVE) -std=c99 -Wall -Wextra -Werror $(SANITIZER_FLAGS) -g -O1 $(INC) -o $@ tests/crypto_driver.c $(SRCS)

$(BUILD)/forge_test: tests/forge_test.c $(SRCS) $(HDRS) | $(BUILD)
	$(CC_NATIVE) $(WARN) -O2 $(INC) -o $@ tests/forge_test.c $(SRCS)

$(BUILD)/fuzz_verify: tests/fuzz_verify.c $(SRCS) $(HDRS) | $(BUILD)
	@test -n "$(CLANG)" || { echo "fuzz: clang not found"; exit 1; }
	$(CLANG) $(FUZZER_FLAGS) $(INC) -o $@ tests/fuzz_verify.c $(SRCS)

unit: $(BUILD)/test_crypto
	$(BUILD)/test_crypto

arm: | $(BUILD)
	@for f in $(SRCS); do $(CC_ARM) $(WARN) $(ARM_FLAGS) $(INC) -c $$f -o $(BUILD)/$$(basename $${f%.c}).arm.o || exit 1; done
	@echo "arm-none-eabi-gcc: all crypto sources build with -Werror"

cppcheck:
	$(CPPCHECK) $(CPPCHECK_FLAGS) $(INC) $(SRCS) tests/*.c && echo "cppcheck: clean"

test: unit arm cppcheck

driver: $(BUILD)/crypto_driver
forge: $(BUILD)/forge_test

fuzz: $(BUILD)/fuzz_verify
	mkdir -p $(BUILD)/fuzz_corpus
	$(BUILD)/fuzz_verify -max_total_time=$(FUZZ_SECONDS) -max_len=320 -print_final_stats=1 \
	    $(BUILD)/fuzz_corpus

clean:
	rm -rf $(BUILD)
