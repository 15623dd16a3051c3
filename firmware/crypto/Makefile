# firmware/crypto: the MAC and verifier of the signed link (docs/security.md), plain C99, no
# heap. The firmware build compiles crypto/*.c into every image (firmware/Makefile).
#
#   make test                 unit tests under ASan/UBSan, -Werror builds with gcc and
#                             arm-none-eabi-gcc, cppcheck
#   make driver               the pytest driver (ASan/UBSan) at $(BUILD)/crypto_driver
#   make forge                $(BUILD)/forge_test N SEED: forged and replayed frames at volume
#   make fuzz FUZZ_SECONDS=N  libFuzzer run of the verifier and BLAKE2s for N seconds (clang)

BUILD ?= $(CURDIR)/../build/crypto
CC ?= gcc
CLANG ?= $(shell command -v clang-14 2>/dev/null || command -v clang 2>/dev/null)
ARM_CC ?= arm-none-eabi-gcc
CPPCHECK ?= cppcheck
FUZZ_SECONDS ?= 10

SRCS := wmr_blake2s.c wmr_sign.c wmr_key_block.c wmr_link_auth.c ../core/param_record.c
HDRS := $(wildcard *.h) $(wildcard tests/*.h)
INC := -I. -I../core -I../tests -I../app
WARN := -std=c99 -Wall -Wextra -Werror -pedantic -Wshadow -Wconversion -Wdouble-promotion \
        -Wundef -Wstrict-prototypes -Wmissing-prototypes
SAN := -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer
ARM_FLAGS := -mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16 -O2 \
             -ffunction-sections -fdata-sections

.PHONY: all test unit arm cppcheck driver forge fuzz clean

all: test

$(BUILD):
	mkdir -p $@

SHA256_BASELINE := ../app/signbench/sha256_ref.c

$(BUILD)/test_crypto: tests/test_crypto.c ../tests/check.c $(SHA256_BASELINE) $(SRCS) $(HDRS) | $(BUILD)
	$(CC) $(WARN) $(SAN) -g -O1 $(INC) -o $@ tests/test_crypto.c ../tests/check.c $(SHA256_BASELINE) $(SRCS) -lm

$(BUILD)/crypto_driver: tests/crypto_driver.c $(SRCS) $(HDRS) | $(BUILD)
	$(CC) -std=c99 -Wall -Wextra -Werror $(SAN) -g -O1 $(INC) -o $@ tests/crypto_driver.c $(SRCS)

$(BUILD)/forge_test: tests/forge_test.c $(SRCS) $(HDRS) | $(BUILD)
	$(CC) $(WARN) -O2 $(INC) -o $@ tests/forge_test.c $(SRCS)

$(BUILD)/fuzz_verify: tests/fuzz_verify.c $(SRCS) $(HDRS) | $(BUILD)
	@test -n "$(CLANG)" || { echo "fuzz: clang not found"; exit 1; }
	$(CLANG) -std=c99 -g -O1 -Wall -Wextra -Werror -fsanitize=fuzzer,address,undefined \
	    -fno-sanitize-recover=all $(INC) -o $@ tests/fuzz_verify.c $(SRCS)

unit: $(BUILD)/test_crypto
	$(BUILD)/test_crypto

arm: | $(BUILD)
	@for f in $(SRCS); do $(ARM_CC) $(WARN) $(ARM_FLAGS) $(INC) -c $$f -o $(BUILD)/$$(basename $${f%.c}).arm.o || exit 1; done
	@echo "arm-none-eabi-gcc: all crypto sources build with -Werror"

cppcheck:
	$(CPPCHECK) --enable=warning,style,performance,portability --std=c99 --error-exitcode=1 \
	    --inline-suppr -q --suppress=missingIncludeSystem $(INC) $(SRCS) tests/*.c && echo "cppcheck: clean"

test: unit arm cppcheck

driver: $(BUILD)/crypto_driver
forge: $(BUILD)/forge_test

fuzz: $(BUILD)/fuzz_verify
	mkdir -p $(BUILD)/fuzz_corpus
	$(BUILD)/fuzz_verify -max_total_time=$(FUZZ_SECONDS) -max_len=320 -print_final_stats=1 \
	    $(BUILD)/fuzz_corpus

clean:
	rm -rf $(BUILD)
