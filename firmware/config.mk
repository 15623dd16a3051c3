# Build settings for firmware/Makefile. Override on the command line: make stm32f4 HIL=1
# Wheel PD loop rate in Hz: 10 (default) or 100 (any multiple of the control rate up to 1000).
PD_RATE_HZ ?= 10
# Control rate in Hz (the outer loop: law, MLP, MRAC, one TELEMETRY a step): empty = the protocol
# definition's default (protocol/wmr.toml control_period_ms); else one of its control_periods_ms as
# a rate in Hz. Reported in BUILD_INFO; a set value gets its own build directory (-cN).
CONTROL_RATE_HZ ?=
# STM32 only: 1 = sensors and actuators as HIL messages over USART2 (QEMU, lockstep runs);
# 0 = PWM timers, direction GPIOs and encoder timers (a real robot). Native is always HIL.
HIL ?= 0
# STM32 board: the name of a description in boards/ (boards/NAME.toml; docs/boards.md).
DEFAULT_BOARD := wmr_f405
BOARD ?= $(DEFAULT_BOARD)
# Application folder under app/: control (the 10 Hz control application), echo (bring-up).
APP ?= control
# Size limits of the STM32 image (a port to an STM32F103C8-class part must also fit). The control
# application keeps to issue 14's 28 KB of flash, signed link included (issue 15 allows that link
# at most 2 KB over the 28 KB; it costs about 2.0 KB and fits within: docs/firmware.md, "The
# budget"), and issue 14's 8 KB of RAM (docs/firmware.md, "RAM"); the bring-up and bench apps may
# use up to 64 KB of flash and 20 KB of RAM (the bench apps hold extra messages and a decoder of
# their own).
FLASH_LIMIT ?= $(if $(filter control,$(APP)),28672,65536)
# The signed link (issue 15): 1 (default) = every link frame through the gate (crypto/, the MAC and
# verifier; app/control/link_gate.c); 0 = a build without it for a wired, trusted link: no MAC, no
# key, signed frames dropped, KEY_SET refused (app/control/unsigned/link_gate_none.c), within issue
# 14's 28 KB. The build directory name carries -unsigned.
SIGNED_LINK ?= 1
RAM_LIMIT ?= $(if $(filter control,$(APP)),8192,20480)

# Most instructions one 10 Hz control tick of the PROPOSED controller may take on the STM32
# (`make tick-check`: tickbench under QEMU -icount): issue 14's budget (docs/firmware.md).
TICK_LIMIT ?= 8000

CC_NATIVE ?= gcc
CROSS ?= arm-none-eabi-
CC_ARM := $(CROSS)gcc
CLANG ?= $(shell command -v clang-14 2>/dev/null || command -v clang 2>/dev/null)
CPPCHECK ?= cppcheck
# how long `make fuzz` runs each fuzzer [s]
FUZZ_SECONDS ?= 10
OPT_NATIVE ?= -O2
OPT_STM32 ?= -O2
