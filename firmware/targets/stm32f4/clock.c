/* Clock setup from the board file (boards/<name>.toml -> board.h): the PLL from the HSE
 * (a crystal, or an external clock with HSE bypass), the AHB/APB prescalers and the flash wait
 * states. Every wait on a ready flag is bounded (docs/boards.md, "a crystal that never starts"):
 *   - the crystal never becomes ready (not fitted, broken, wrong load capacitors): HSE is turned
 *     off again and the PLL runs from the 16 MHz HSI with the same VCO input, so SYSCLK and every
 *     bus clock are what the board file says, only less accurate (HSI +-1 %: fine for 115200
 *     baud and the PWM, it shows as "PLL from HSI: no crystal" in the board description);
 *   - the PLL does not lock either: the chip stays on the plain 16 MHz HSI (reset state) with no
 *     prescalers, and the drivers are set up for 16 MHz.
 *
 * An RCC whose HSION bit reads back 0 is not silicon (HSI is on out of reset and HSION reads 1):
 * that is QEMU, whose RCC is not emulated (it reads 0, so no flag would ever come up), and whose
 * core and SysTick run at a fixed 168 MHz. There the setup stops at once: the core clock is
 * QEMU's, the bus clocks are the board file's (so the drivers compute the same PSC, ARR and BRR
 * as on the board, which is what the register-level tests check). */
#include "board.h"
#include "regs.h"
#include "target.h"

/* Loop iterations for each ready flag: HSE start-up takes ~2 ms; 200000 iterations of a
 * 4-cycle loop are ~50 ms at 16 MHz. */
#define CLOCK_READY_SPINS 200000u


static bool wait_set(const volatile uint32_t *reg, uint32_t mask, uint32_t value)
{
    for (uint32_t i = 0u; i < CLOCK_READY_SPINS; i++) {
        if ((*reg & mask) == value) {
            return true;
        }
    }
    return false;
}

static bool start_pll(bool from_hse)
{
    const uint32_t m = from_hse ? BOARD_PLL_M_HSE : BOARD_PLL_M_HSI;
    RCC_CR &= ~RCC_CR_PLLON;
    if (!wait_set(&RCC_CR, RCC_CR_PLLRDY, 0u)) {
        return false;
    }
    uint32_t pllcfgr = m | (BOARD_PLL_N << 6) | (BOARD_PLL_Q << 24);
    pllcfgr |= BOARD_PLL_P_BITS << 16; /* fields that are 0 on some boards: one at a time */
    if (from_hse) {
        pllcfgr |= RCC_PLLCFGR_SRC_HSE;
    }
    RCC_PLLCFGR = pllcfgr;
    RCC_CR |= RCC_CR_PLLON;
    return wait_set(&RCC_CR, RCC_CR_PLLRDY, RCC_CR_PLLRDY);
}

static bool switch_to_pll(void)
{
    /* More wait states before the faster clock; the setting must read back (not on QEMU). */
    FLASH_ACR = FLASH_ACR_PRFTEN | FLASH_ACR_ICEN | FLASH_ACR_DCEN | BOARD_FLASH_WAIT_STATES;
    if ((FLASH_ACR & FLASH_ACR_LATENCY_MASK) != BOARD_FLASH_WAIT_STATES) {
        return false;
    }
    uint32_t cfgr = RCC_CFGR & ~((0xFu << RCC_CFGR_HPRE_SHIFT) | (0x7u << RCC_CFGR_PPRE1_SHIFT) |
                                 (0x7u << RCC_CFGR_PPRE2_SHIFT) | RCC_CFGR_SW_MASK);
    cfgr |= BOARD_HPRE_BITS << RCC_CFGR_HPRE_SHIFT; /* fields that are 0 on some boards */
    cfgr |= BOARD_PPRE1_BITS << RCC_CFGR_PPRE1_SHIFT;
    cfgr |= BOARD_PPRE2_BITS << RCC_CFGR_PPRE2_SHIFT;
    RCC_CFGR = cfgr | RCC_CFGR_SW_PLL;
    return wait_set(&RCC_CFGR, RCC_CFGR_SW_MASK << RCC_CFGR_SWS_SHIFT,
                    RCC_CFGR_SW_PLL << RCC_CFGR_SWS_SHIFT);
}

static clock_config_t on_hsi(void)
{
    /* Back to the reset state: HSI, no prescalers, no wait states needed. */
    RCC_CFGR &= ~(RCC_CFGR_SW_MASK | (0xFu << RCC_CFGR_HPRE_SHIFT) |
                  (0x7u << RCC_CFGR_PPRE1_SHIFT) | (0x7u << RCC_CFGR_PPRE2_SHIFT));
    RCC_CR &= ~RCC_CR_PLLON;
    clock_config_t c = {CLOCK_SOURCE_HSI, BOARD_HSI_HZ, BOARD_HSI_HZ, BOARD_HSI_HZ, BOARD_HSI_HZ};
    return c;
}

clock_config_t clock_init(void)
{
    RCC_CR |= RCC_CR_HSION;
    if ((RCC_CR & RCC_CR_HSION) == 0u) {
        clock_config_t emulated = {CLOCK_SOURCE_EMULATED, BOARD_EMULATOR_SYSCLK_HZ, BOARD_PCLK1_HZ,
                                   BOARD_PCLK2_HZ, BOARD_APB1_TIMER_HZ};
        return emulated;
    }
    (void)wait_set(&RCC_CR, RCC_CR_HSIRDY, RCC_CR_HSIRDY); /* HSI is running out of reset */

    clock_source_t source = CLOCK_SOURCE_PLL_HSE;
#if BOARD_HSE_BYPASS
    RCC_CR |= RCC_CR_HSEBYP; /* an external clock on OSC_IN: set while HSE is off */
#endif
    RCC_CR |= RCC_CR_HSEON;
    bool pll_ok = false;
    if (wait_set(&RCC_CR, RCC_CR_HSERDY, RCC_CR_HSERDY)) {
        pll_ok = start_pll(true);
    }
    if (!pll_ok) {
        RCC_CR &= ~(RCC_CR_HSEON | RCC_CR_HSEBYP);
        source = CLOCK_SOURCE_PLL_HSI;
        pll_ok = start_pll(false);
    }
    if (!pll_ok || !switch_to_pll()) {
        return on_hsi();
    }
    clock_config_t c;
    c.source = source;
    c.sysclk_hz = BOARD_SYSCLK_HZ;
    c.pclk1_hz = BOARD_PCLK1_HZ;
    c.pclk2_hz = BOARD_PCLK2_HZ;
    c.apb1_timer_hz = BOARD_APB1_TIMER_HZ;
    return c;
}
