# wmr-fil firmware. Targets:
#   native    POSIX build: build/native*/wmr-native
#   stm32f4   STM32F405 image: build/stm32f4*/wmr.elf .bin .hex, prints flash and RAM use and
#             fails over FLASH_LIMIT / RAM_LIMIT, and when the worst-case stack
#             (tools/stack_depth.py) exceeds the stack the linker script reserves
#   size-report  the image's flash and RAM by module, from the linker map (JSON=1: as JSON)
#   tick-check  the 10 Hz control tick's instructions under QEMU -icount (APP=tickbench HIL=1);
#             fails over TICK_LIMIT
#   test      every C unit test under ASan + UBSan: core/ (unit-tests), the control app's pieces
#             (app-unit-tests), the signed link's (crypto/Makefile) and the protocol codec's
#             (proto/Makefile)
#   hostcodec the frame codec's COBS and CRC-32C (proto/) as a shared library: the host's compiled
#             framing (host/wmrfil/protocol/ccodec.py loads it with ctypes)
#   corelib   core/ as a shared library (no sanitizers) for the pytest equivalence tests; gainlib
#             the gain MLP alone for the export's error measurement; GAIN_MLP_FLOAT=1 the float weights
# GAIN_HEADER_DIR= (every build): a folder whose gain_mlp.h (and proposed_options.h, if it has
#             one) replace generated/'s: the export's error measurement, and the firmware built
#             for one robot's improved controller (host/wmrfil/fil/controller_build.py)
#   abi-layout, clock-sim  the tests' host-side check programs (see their section below)
#   cppcheck  static analysis of everything here (CPPCHECK_DIRS= fewer folders); fails on any finding
#   fuzz      the signed-link verifier's fuzzer (crypto/) and the protocol fuzzers (proto/)
#   clean
#   print-dirs  the build directories of the given settings (for scripts and tests)
# Every other tool (pytest, host-tool export, the benches) builds through these targets: this file
# and the sources.mk and flags.mk it includes are the only places that know the sources and the
# flags (crypto/ and proto/'s Makefiles take their flags from flags.mk too).
# Settings (config.mk): PD_RATE_HZ=10|100, CONTROL_RATE_HZ (a rate of the definition; -cN directories), HIL=0|1 (STM32), SIGNED_LINK=1|0, APP=<folder under app/>,
# BOARD=<name of firmware/boards/NAME.toml> (STM32; docs/boards.md). The build
# directory name carries HIL and a bring-up app (echo, clock, corebench, tickbench): build/stm32f4-hil,
# build/native-echo. The application proper always builds to build/native/wmr-native and
# build/stm32f4[-hil]/wmr.elf, the paths the emulator launcher runs. A change of any other
# setting (PD_RATE_HZ, flags) rebuilds in place (each directory keeps a .flags stamp). A board
# other than the default one builds to build/stm32f4[-hil][-app]-BOARD. The board header
# (targets/stm32f4/boards/BOARD/board.h) is generated from the board file and committed:
# `make boards` regenerates every board's (tools/boardgen.py; the tests check for drift).
# The protocol codec (proto/sources.mk) is compiled into native and STM32 builds.

include config.mk
include flags.mk

.DEFAULT_GOAL := all
.PHONY: all native stm32f4 stm32f4-hil size-report tick-check print-dirs test unit-tests app-unit-tests corelib gainlib hostcodec \
        abi-layout clock-sim \
        cppcheck \
        fuzz clean boards FORCE

Q := $(if $(V),,@)
BUILD ?= build

BRINGUP_APPS := echo clock corebench tickbench signbench
APP_VARIANT := $(if $(filter $(BRINGUP_APPS),$(APP)),-$(APP))
BOARD_HEADER_DIR := targets/stm32f4/boards/$(BOARD)
ifeq ($(wildcard $(BOARD_HEADER_DIR)/board.h),)
$(error unknown BOARD '$(BOARD)': no $(BOARD_HEADER_DIR)/board.h (boards: $(notdir $(wildcard targets/stm32f4/boards/*)); a new firmware/boards/NAME.toml needs `make boards`))
endif
BOARD_VARIANT := $(if $(filter $(DEFAULT_BOARD),$(BOARD)),,-$(BOARD))
RATE_VARIANT := $(if $(CONTROL_RATE_HZ),-c$(CONTROL_RATE_HZ))
LINK_VARIANT := $(if $(filter 0,$(SIGNED_LINK)),-unsigned)
ifeq ($(filter 0 1,$(SIGNED_LINK)),)
$(error SIGNED_LINK must be 0 or 1, not '$(SIGNED_LINK)')
endif
VARIANT := $(if $(filter 1,$(HIL)),-hil)$(APP_VARIANT)$(LINK_VARIANT)$(BOARD_VARIANT)$(RATE_VARIANT)
NATIVE_VARIANT := $(APP_VARIANT)$(LINK_VARIANT)$(if $(SANITIZE),-san)$(RATE_VARIANT)

INCLUDES := $(if $(GAIN_HEADER_DIR),-I$(GAIN_HEADER_DIR)) -I. -Icore -Icrypto -Ihal -Iapp -Iconfig -Igenerated

# The wire-protocol codec (it defines WMR_PROTO_SRCS).
WMR_PROTO_DIR := proto/
include $(WMR_PROTO_DIR)sources.mk
PROTO_INCLUDES := -I$(WMR_PROTO_DIR)
COMMON_CFLAGS := -std=c99 -fno-math-errno $(WARNINGS) $(INCLUDES) -DWMR_PD_RATE_HZ=$(PD_RATE_HZ) -MMD -MP \
                 $(if $(CONTROL_RATE_HZ),-DWMR_CONTROL_RATE_HZ_SETTING=$(CONTROL_RATE_HZ)u)
# the build id the application reports (git describe of the sources; apps have a fallback)
BUILD_ID ?= $(shell git describe --always --dirty 2>/dev/null | cut -c1-31)
APP_CFLAGS := $(if $(BUILD_ID),-DWMR_BUILD_ID='"$(BUILD_ID)"')

CORE_SRC := $(sort $(wildcard core/*.c))
# the signed link's MAC and verifier (crypto/Makefile has its own tests and fuzzer); SIGNED_LINK=0:
# only the stored key block (the parameter record keeps it), and the gate without the MAC
CRYPTO_SRC := $(if $(filter 0,$(SIGNED_LINK)),crypto/wmr_key_block.c,$(sort $(wildcard crypto/*.c)))
link_gate = $(if $(filter 0,$(SIGNED_LINK)),$(patsubst app/control/link_gate.c,app/control/unsigned/link_gate_none.c,$(1)),$(1))
APP_SRC := $(call link_gate,$(sort $(wildcard app/$(APP)/*.c)))
# the control app's pieces without its main loop (the tick bench and the app unit tests drive them)
CONTROL_SRC := $(call link_gate,$(filter-out app/control/app_main.c,$(sort $(wildcard app/control/*.c))))
# tickbench (issue 8: cost of the whole 10 Hz tick) drives the control app's state machine
ifeq ($(APP),tickbench)
APP_SRC += $(CONTROL_SRC)
endif
STM32_SRC := $(sort $(wildcard targets/stm32f4/*.c))
NATIVE_SRC := $(sort $(wildcard targets/native/*.c))
TEST_SRC := $(sort $(wildcard tests/*.c))

ifeq ($(APP_SRC),)
$(error no sources in app/$(APP)/)
endif

# The rules of one host build directory (native, tests, app tests, lib): DIR/%.o from %.c with
# $(CC_NATIVE) and the flags in the variable named FLAGS, rebuilt in place when those flags change
# (DIR/.flags keeps the last ones). $(eval $(call host_objects,DIR,FLAGS)) after DIR is set.
define host_objects
$(1)/%.o: %.c $(1)/.flags
	@mkdir -p $$(@D)
	@echo "  CC $$<"
	$$(Q)$$(CC_NATIVE) $$($(2)) -c -o $$@ $$<

$(1)/.flags: FORCE
	@mkdir -p $$(@D)
	@echo '$$(CC_NATIVE) $$($(2))' | cmp -s - $$@ || echo '$$(CC_NATIVE) $$($(2))' > $$@
endef

all: native stm32f4 test

# ---- native ----------------------------------------------------------------------------
NATIVE_DIR := $(BUILD)/native$(NATIVE_VARIANT)
NATIVE_SAN := $(if $(SANITIZE),$(SANITIZER_FLAGS))
NATIVE_CFLAGS := $(COMMON_CFLAGS) $(APP_CFLAGS) $(OPT_NATIVE) -g $(NATIVE_SAN) -DWMR_HIL=1 -Itargets/native \
                 $(PROTO_INCLUDES)
NATIVE_OBJ := $(patsubst %.c,$(NATIVE_DIR)/%.o,$(CORE_SRC) $(CRYPTO_SRC) $(APP_SRC) $(NATIVE_SRC) $(WMR_PROTO_SRCS))

native: $(NATIVE_DIR)/wmr-native

$(NATIVE_DIR)/wmr-native: $(NATIVE_OBJ)
	@echo "  LD $@"
	$(Q)$(CC_NATIVE) $(NATIVE_CFLAGS) -o $@ $^ -lm
	@echo "native: $@"

$(eval $(call host_objects,$(NATIVE_DIR),NATIVE_CFLAGS))

# ---- STM32F405 -------------------------------------------------------------------------
STM32_DIR := $(BUILD)/stm32f4$(VARIANT)
STM32_CFLAGS := $(COMMON_CFLAGS) $(ARCH_FLAGS) $(OPT_STM32) -g -fstack-usage -ffunction-sections \
                -fdata-sections -fno-common -DWMR_HIL=$(HIL) -I$(BOARD_HEADER_DIR) -Itargets/stm32f4 \
                $(PROTO_INCLUDES) \
                $(APP_CFLAGS)
# The image is built for speed (OPT_STM32) only where it pays in the control tick's instructions
# and for size (OPT_STM32_COLD, after it on the command line) everywhere else. Measured (issues 14,
# 15; docs/firmware.md): -O2 pays in the frame's CRC and COBS and the kinematic law; the rest of
# the core at -Os takes less flash and even fewer instructions a tick (the trigonometry is shorter
# at -Os), and so does the gain kernel's C around its assembly row loops (6 fewer).
STM32_HOT_SRC ?= core/kinematic.c $(addprefix $(WMR_PROTO_DIR),wmr_cobs.c wmr_crc32c.c)
OPT_STM32_COLD ?= -Os
# Link-time optimisation (LTO=1, the default): the image's code is optimised as one unit at link
# time, each function at the level its file was compiled with (-O2 hot, -Os cold): cross-file
# inlining and constant propagation into the codec and the app took 3.4 KB of flash and 417
# instructions a tick (docs/firmware.md, "Flash"). The gain kernel stays out (STM32_NO_LTO_SRC):
# its assembly row loops load constants from literal pools that must stay near the code. The link
# step writes the -fstack-usage file of the optimised code (wmr.elf.ltrans0.ltrans.su) that the
# stack gate reads; -ffunction-sections there keeps one section per function for size-report.
LTO ?= 1
STM32_NO_LTO_SRC ?= core/nn_gains.c
LTO_CFLAGS := $(if $(filter 1,$(LTO)),-flto)
LTO_LDFLAGS := $(if $(filter 1,$(LTO)),-flto -flto-partition=one -fstack-usage -ffunction-sections -fdata-sections)
stm32_opt = $(if $(filter $(1),$(STM32_HOT_SRC)),,$(OPT_STM32_COLD)) $(if $(filter $(1),$(STM32_NO_LTO_SRC)),,$(LTO_CFLAGS))
STM32_LDFLAGS := $(ARCH_FLAGS) -T targets/stm32f4/stm32f405.ld -nostartfiles --specs=nano.specs \
                 -Wl,--gc-sections -Wl,-Map=$(STM32_DIR)/wmr.map $(LTO_LDFLAGS)
STM32_OBJ := $(patsubst %.c,$(STM32_DIR)/%.o,$(CORE_SRC) $(CRYPTO_SRC) $(APP_SRC) $(STM32_SRC) $(WMR_PROTO_SRCS))

# the size gate, then the stack gate: the worst-case stack (-fstack-usage frames along the call
# graph, interrupts nested on top) must fit the linker script's reservation
stm32f4: $(STM32_DIR)/wmr.bin $(STM32_DIR)/wmr.hex
	@tools/size_check.sh $(CROSS)size $(STM32_DIR)/wmr.elf $(FLASH_LIMIT) $(RAM_LIMIT)
	@python3 tools/stack_depth.py $(STM32_DIR)/wmr.elf $(STM32_DIR) --objdump $(CROSS)objdump \
	  --size-tool $(CROSS)size $(if $(filter tickbench,$(APP)),--indirect pack_send)

stm32f4-hil:
	$(MAKE) stm32f4 HIL=1

# the tick gate (tools/tick_check.sh): deterministic instruction counts, like the size gate
tick-check:
	$(Q)$(MAKE) --no-print-directory stm32f4 APP=tickbench HIL=1 > /dev/null
	@tools/tick_check.sh $(BUILD)/stm32f4-hil-tickbench$(BOARD_VARIANT)$(RATE_VARIANT)/wmr.elf $(TICK_LIMIT)

print-dirs:
	@echo "NATIVE_DIR=$(NATIVE_DIR) STM32_DIR=$(STM32_DIR)"

boards:
	python3 ../tools/boardgen.py

size-report: $(STM32_DIR)/wmr.elf
	@python3 tools/size_by_module.py $(STM32_DIR)/wmr.map --elf $(STM32_DIR)/wmr.elf \
	  --objdump $(CROSS)objdump --nm $(CROSS)nm $(if $(JSON),--json)

$(STM32_DIR)/wmr.elf: $(STM32_OBJ) targets/stm32f4/stm32f405.ld
	@echo "  LD $@"
	$(Q)rm -f $(STM32_DIR)/*.ltrans*.su
	$(Q)$(CC_ARM) $(STM32_LDFLAGS) -o $@ $(STM32_OBJ) -lm

$(STM32_DIR)/wmr.bin: $(STM32_DIR)/wmr.elf
	$(Q)$(CROSS)objcopy -O binary $< $@

$(STM32_DIR)/wmr.hex: $(STM32_DIR)/wmr.elf
	$(Q)$(CROSS)objcopy -O ihex $< $@

$(STM32_DIR)/%.o: %.c $(STM32_DIR)/.flags
	@mkdir -p $(@D)
	@echo "  CC $<"
	$(Q)rm -f $(@:.o=.su)
	$(Q)$(CC_ARM) $(STM32_CFLAGS) $(call stm32_opt,$<) -c -o $@ $<

$(STM32_DIR)/.flags: FORCE
	@mkdir -p $(@D)
	@echo '$(CC_ARM) $(STM32_CFLAGS) hot: $(STM32_HOT_SRC) cold: $(OPT_STM32_COLD) lto: $(LTO) $(STM32_NO_LTO_SRC) ld: $(STM32_LDFLAGS)' | cmp -s - $@ || \
	 echo '$(CC_ARM) $(STM32_CFLAGS) hot: $(STM32_HOT_SRC) cold: $(OPT_STM32_COLD) lto: $(LTO) $(STM32_NO_LTO_SRC) ld: $(STM32_LDFLAGS)' > $@

# ---- unit tests (ASan + UBSan) ---------------------------------------------------------
TEST_DIR := $(BUILD)/tests
TEST_CFLAGS := $(COMMON_CFLAGS) -O1 -g $(SANITIZER_FLAGS) -Itests
TEST_OBJ := $(patsubst %.c,$(TEST_DIR)/%.o,$(CORE_SRC) $(TEST_SRC))

test: unit-tests app-unit-tests
	$(MAKE) -C crypto test BUILD=$(abspath $(BUILD))/crypto
	$(MAKE) -C proto test

unit-tests: $(TEST_DIR)/run_tests
	$(SANITIZER_ENV) $(TEST_DIR)/run_tests

$(TEST_DIR)/run_tests: $(TEST_OBJ)
	@echo "  LD $@"
	$(Q)$(CC_NATIVE) $(TEST_CFLAGS) -o $@ $^ -lm

$(eval $(call host_objects,$(TEST_DIR),TEST_CFLAGS))

# ---- app unit tests (ASan + UBSan), one build per PD rate ------------------------------
APP_TEST_DIR := $(BUILD)/app-tests-pd$(PD_RATE_HZ)$(RATE_VARIANT)
APP_TEST_CFLAGS := $(TEST_CFLAGS) -Iapp/control $(PROTO_INCLUDES)
APP_TEST_OBJ := $(patsubst %.c,$(APP_TEST_DIR)/%.o,app/control/tests/test_app_units.c tests/check.c \
                  $(CORE_SRC) $(CRYPTO_SRC) $(CONTROL_SRC) $(WMR_PROTO_SRCS))

app-unit-tests: $(APP_TEST_DIR)/app_units
	$(SANITIZER_ENV) $(APP_TEST_DIR)/app_units

$(APP_TEST_DIR)/app_units: $(APP_TEST_OBJ)
	@echo "  LD $@"
	$(Q)$(CC_NATIVE) $(APP_TEST_CFLAGS) -o $@ $^ -lm

$(eval $(call host_objects,$(APP_TEST_DIR),APP_TEST_CFLAGS))

# ---- core as a shared library for ctypes -----------------------------------------------
LIB_DIR := $(BUILD)/lib
LIB_CFLAGS := $(COMMON_CFLAGS) $(OPT_NATIVE) -fPIC \
              $(if $(GAIN_MLP_FLOAT),-DWMR_GAIN_MLP_FLOAT)

# gainlib: the gain MLP alone, all the export's error measurement calls (compiling all of core
# there cost the export a third of its time)
GAINLIB_SRC := core/nn_gains.c

corelib: $(LIB_DIR)/libwmrcore.so
gainlib: $(LIB_DIR)/libwmrgain.so

$(LIB_DIR)/libwmrcore.so: $(patsubst %.c,$(LIB_DIR)/%.o,$(CORE_SRC)) $(LIB_DIR)/.flags
	@echo "  LD $@"
	$(Q)$(CC_NATIVE) -shared -o $@ $(filter %.o,$^) -lm

$(LIB_DIR)/libwmrgain.so: $(patsubst %.c,$(LIB_DIR)/%.o,$(GAINLIB_SRC)) $(LIB_DIR)/.flags
	@echo "  LD $@"
	$(Q)$(CC_NATIVE) -shared -o $@ $(filter %.o,$^) -lm

$(eval $(call host_objects,$(LIB_DIR),LIB_CFLAGS))

# ---- the frame codec's COBS and CRC-32C for the host (ctypes) --------------------------
# The same C the firmware frames with; host processes may build it at once (a sweep's workers), so
# every file is written under a temporary name and renamed into place.
HOSTCODEC_DIR := $(BUILD)/hostcodec
HOSTCODEC_SRC := $(addprefix $(WMR_PROTO_DIR),wmr_cobs.c wmr_crc32c.c)
HOSTCODEC_CFLAGS := $(COMMON_CFLAGS) $(PROTO_INCLUDES) $(OPT_NATIVE) -fPIC

hostcodec: $(HOSTCODEC_DIR)/libwmrcodec.so

$(HOSTCODEC_DIR)/libwmrcodec.so: $(patsubst %.c,$(HOSTCODEC_DIR)/%.o,$(HOSTCODEC_SRC)) $(HOSTCODEC_DIR)/.flags
	@echo "  LD $@"
	$(Q)$(CC_NATIVE) -shared -o $@.$$$$.tmp $(filter %.o,$^) && mv -f $@.$$$$.tmp $@

$(HOSTCODEC_DIR)/%.o: %.c $(HOSTCODEC_DIR)/.flags
	@mkdir -p $(@D)
	@echo "  CC $<"
	$(Q)$(CC_NATIVE) $(HOSTCODEC_CFLAGS) -c -o $@.$$$$.tmp $< -MF $@.$$$$.d.tmp -MT $@ && \
	  mv -f $@.$$$$.d.tmp $(@:.o=.d) && mv -f $@.$$$$.tmp $@

$(HOSTCODEC_DIR)/.flags: FORCE
	@mkdir -p $(@D)
	@echo '$(CC_NATIVE) $(HOSTCODEC_CFLAGS)' | cmp -s - $@ || echo '$(CC_NATIVE) $(HOSTCODEC_CFLAGS)' > $@

# ---- the tests' host-side check programs (so pytest names no source and no flag) -------
#   abi-layout LAYOUT_SRC=F OUT=EXE   a program printing sizeof/offsetof of the core's structs
#                                     (tests/firmware/test_abi.py writes F from tests/core_abi.py)
#   clock-sim BOARD=B SIM_DIR=D OUT=EXE  targets/stm32f4's clock.c and watchdog.c against D's
#                                     simulated RCC (tests/robot/test_clock_tree.py)
CHECK_PROGRAM_CFLAGS := -std=c99 -Wall -Wextra -Werror -O1 -g
abi-layout:
	@test -n "$(LAYOUT_SRC)" -a -n "$(OUT)" || { echo "abi-layout: give LAYOUT_SRC=file.c OUT=exe"; exit 2; }
	$(Q)$(CC_NATIVE) $(CHECK_PROGRAM_CFLAGS) -Icore -Igenerated -o $(OUT) $(LAYOUT_SRC)

CLOCK_SRC := targets/stm32f4/clock.c targets/stm32f4/watchdog.c
clock-sim:
	@test -n "$(SIM_DIR)" -a -n "$(OUT)" || { echo "clock-sim: give BOARD=name SIM_DIR=dir OUT=exe"; exit 2; }
	$(Q)$(CC_NATIVE) $(CHECK_PROGRAM_CFLAGS) -fsanitize=address,undefined -include $(SIM_DIR)/fake_rcc.h \
	  -I$(BOARD_HEADER_DIR) -Itargets/stm32f4 $(CLOCK_SRC) $(SIM_DIR)/clock_sim.c -o $(OUT)

# ---- static analysis -------------------------------------------------------------------
CPPCHECK_DIRS ?= core crypto hal app config targets tests $(wildcard generated/*.h)
cppcheck:
	$(CPPCHECK) $(CPPCHECK_FLAGS) -DWMR_PD_RATE_HZ=$(PD_RATE_HZ) \
	  $(INCLUDES) -Iapp/control $(PROTO_INCLUDES) -I$(BOARD_HEADER_DIR) -Itargets/stm32f4 -Itargets/native \
	  $(CPPCHECK_DIRS)

# ---- fuzzing (the protocol decoder lives in proto/) ------------------------------------
fuzz:
	$(MAKE) -C crypto fuzz BUILD=$(abspath $(BUILD))/crypto
	$(MAKE) -C proto fuzz

clean:
	rm -rf $(BUILD)

-include $(shell find $(BUILD) -name '*.d' 2>/dev/null)
