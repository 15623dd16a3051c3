/* Clock setup: 168 MHz from the PLL (HSE crystal, else HSI), APB1 42 MHz, APB2 84 MHz.
 * Every wait on a ready flag is bounded: QEMU's RCC is not emulated and reads as 0, so a flag
 * never comes up there and the setup falls back, in order, to PLL-from-HSI and to the plain
 * 16 MHz HSI (which is what the chip runs on out of reset).
 *
 * An RCC whose HSION bit reads back 0 is not silicon (HSI is on out of reset and HSION reads 1):
 * that is QEMU, whose core and SysTick run at a fixed 168 MHz. Assuming HSI there would make the
 * firmware's clock run 10.5 times fast, so the emulator's clock is assumed instead. */
#include "board.h"
#include "regs.h"
#include "target.h"

/* Loop iterations for each ready flag: HSE start-up takes ~2 ms; 200000 iterations of a
 * 4-cycle loop are ~50 ms at 16 MHz. */
#define CLOCK_READY_SPINS 200000u

/* PLL: VCO input 1 MHz (M = input MHz), VCO 336 MHz (N), SYSCLK = VCO / 2, USB clock / 7 */
#define PLL_N 336u
#define PLL_Q 7u
#define PLL_SYSCLK_HZ 168000000u
#define FLASH_WAIT_STATES_168MHZ 5u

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
    const uint32_t input_mhz = (from_hse ? BOARD_HSE_HZ : BOARD_HSI_HZ) / 1000000u;
    RCC_CR &= ~RCC_CR_PLLON;
    if (!wait_set(&RCC_CR, RCC_CR_PLLRDY, 0u)) {
        return false;
    }
    /* P = 2 is encoded as 0 in bits 17:16 */
    RCC_PLLCFGR = input_mhz | (PLL_N << 6) | (PLL_Q << 24) | (from_hse ? RCC_PLLCFGR_SRC_HSE : 0u);
    RCC_CR |= RCC_CR_PLLON;
    return wait_set(&RCC_CR, RCC_CR_PLLRDY, RCC_CR_PLLRDY);
}

static bool switch_to_pll(void)
{
    /* More wait states before the faster clock; the setting must read back (not on QEMU). */
    FLASH_ACR = FLASH_ACR_PRFTEN | FLASH_ACR_ICEN | FLASH_ACR_DCEN | FLASH_WAIT_STATES_168MHZ;
    if ((FLASH_ACR & FLASH_ACR_LATENCY_MASK) != FLASH_WAIT_STATES_168MHZ) {
        return false;
    }
    RCC_CFGR = (RCC_CFGR & ~((0xFu << RCC_CFGR_HPRE_SHIFT) | (0x7u << RCC_CFGR_PPRE1_SHIFT) |
                             (0x7u << RCC_CFGR_PPRE2_SHIFT) | RCC_CFGR_SW_MASK)) |
               (RCC_CFGR_PPRE_DIV4 << RCC_CFGR_PPRE1_SHIFT) |
               (RCC_CFGR_PPRE_DIV2 << RCC_CFGR_PPRE2_SHIFT) | RCC_CFGR_SW_PLL;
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
        const uint32_t f = BOARD_EMULATOR_SYSCLK_HZ;
        clock_config_t emulated = {CLOCK_SOURCE_EMULATED, f, f / 4u, f / 2u, f / 2u};
        return emulated;
    }
    (void)wait_set(&RCC_CR, RCC_CR_HSIRDY, RCC_CR_HSIRDY); /* HSI is running out of reset */

    clock_source_t source = CLOCK_SOURCE_PLL_HSE;
    RCC_CR |= RCC_CR_HSEON;
    bool pll_ok = false;
    if (wait_set(&RCC_CR, RCC_CR_HSERDY, RCC_CR_HSERDY)) {
        pll_ok = start_pll(true);
    }
    if (!pll_ok) {
        RCC_CR &= ~RCC_CR_HSEON;
        source = CLOCK_SOURCE_PLL_HSI;
        pll_ok = start_pll(false);
    }
    if (!pll_ok || !switch_to_pll()) {
        return on_hsi();
    }
    clock_config_t c;
    c.source = source;
    c.sysclk_hz = PLL_SYSCLK_HZ;
    c.pclk1_hz = PLL_SYSCLK_HZ / 4u;
    c.pclk2_hz = PLL_SYSCLK_HZ / 2u;
    c.apb1_timer_hz = 2u * c.pclk1_hz;
    return c;
}
