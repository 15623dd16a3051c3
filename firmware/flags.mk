# The compiler and checker flags every firmware build shares, written once. firmware/Makefile
# includes this file, and so do the protocol codec's and the signed link's own Makefiles
# (proto/Makefile, crypto/Makefile: their unit tests, cross-build checks and fuzzers). The tools'
# names are settings (config.mk); what each build adds to these flags stays in its Makefile.
WARNINGS := -Wall -Wextra -Werror -Wshadow -Wdouble-promotion -Wconversion -Wundef \
            -Wstrict-prototypes -Wmissing-prototypes
# the STM32F405's Cortex-M4 with its single-precision FPU
ARCH_FLAGS := -mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16
# the unit tests (and SANITIZE=1 native builds): AddressSanitizer and UBSan, the first error fatal
SANITIZER_FLAGS := -fsanitize=address,undefined,float-cast-overflow -fno-omit-frame-pointer \
                   -fno-sanitize-recover=all
SANITIZER_ENV := ASAN_OPTIONS=detect_leaks=1:abort_on_error=0 UBSAN_OPTIONS=print_stacktrace=1
# libFuzzer targets (clang)
FUZZER_FLAGS := -std=c99 -g -O1 -Wall -Wextra -Werror -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all
CPPCHECK_FLAGS := --std=c99 --enable=warning,style,performance,portability --error-exitcode=1 \
                  --inline-suppr --quiet --suppress=missingIncludeSystem
