/* A simulated RCC and flash ACR for running clock.c on the host (tests/robot/test_clock_tree.py):
 * REG32(addr) points into a register file whose ready flags follow the enable bits, as far as the
 * scenario lets them (a crystal that never starts, a PLL that never locks, an emulator whose
 * registers all read 0). The flags are brought up to date at each REG32 access (a wait loop
 * that keeps a pointer reads what the last access left). Included before regs.h (gcc -include). */
#ifndef FAKE_RCC_H
#define FAKE_RCC_H
#include <stdint.h>

volatile uint32_t *fake_reg(uintptr_t addr);
#define REG32(addr) (*fake_reg((uintptr_t)(addr)))

#endif
