/* Runs the STM32F4 clock set-up (targets/stm32f4/clock.c) on a simulated RCC, one scenario per
 * run: argv[1] = ok | no-crystal | no-crystal-no-pll | emulator; or the reset cause and watchdog
 * start (watchdog.c): argv[1] = reset-by-watchdog | reset-by-pin, argv[2] = the timeout asked.
 * Prints what it chose and the registers it left, as key=value lines for the test to check. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "board.h"
#include "regs.h"
#define main firmware_main /* target.h declares the firmware's int main(void) */
#include "target.h"
#undef main

static uint32_t rcc[0x80 / 4];
static uint32_t flash_if[0x20 / 4];
static uint32_t iwdg[0x10 / 4];
static uint32_t sink;
static int crystal_starts;
static int pll_locks;
static int emulator;
static unsigned long accesses;
static long first_hsebyp = -1;
static long first_hseon = -1;

volatile uint32_t *fake_reg(uintptr_t addr)
{
    accesses++;
    if (emulator) { /* QEMU: an unimplemented device, every read 0 */
        memset(rcc, 0, sizeof rcc);
        memset(flash_if, 0, sizeof flash_if);
    }
    uint32_t *cr = &rcc[0];
    if (!emulator) {
        *cr = (*cr & ~(RCC_CR_HSIRDY | RCC_CR_HSERDY | RCC_CR_PLLRDY)) |
              ((*cr & RCC_CR_HSION) ? RCC_CR_HSIRDY : 0u) |
              ((*cr & RCC_CR_HSEON) && crystal_starts ? RCC_CR_HSERDY : 0u) |
              ((*cr & RCC_CR_PLLON) && pll_locks ? RCC_CR_PLLRDY : 0u);
        uint32_t *cfgr = &rcc[0x08 / 4];
        *cfgr = (*cfgr & ~(0x3u << 2)) | ((*cfgr & 0x3u) << 2); /* SWS follows SW */
    }
    if ((*cr & RCC_CR_HSEBYP) && first_hsebyp < 0) {
        first_hsebyp = (long)accesses;
    }
    if ((*cr & RCC_CR_HSEON) && first_hseon < 0) {
        first_hseon = (long)accesses;
    }
    if (addr >= RCC_BASE && addr < RCC_BASE + sizeof rcc) {
        return &rcc[(addr - RCC_BASE) / 4];
    }
    if (addr >= 0x40003000u && addr < 0x40003000u + sizeof iwdg) {
        return &iwdg[(addr - 0x40003000u) / 4];
    }
    if (addr >= 0x40023C00u && addr < 0x40023C00u + sizeof flash_if) {
        return &flash_if[(addr - 0x40023C00u) / 4];
    }
    return &sink;
}

int main(int argc, char **argv)
{
    const char *scenario = argc > 1 ? argv[1] : "ok";
    if (strncmp(scenario, "reset-by-", 9) == 0) {
        rcc[0x74 / 4] = strcmp(scenario, "reset-by-watchdog") == 0 ? RCC_CSR_IWDGRSTF : (1u << 26); /* PINRSTF */
        reset_cause_latch();
        const uint32_t csr_after = rcc[0x74 / 4];
        iwdg_start((uint32_t)strtoul(argc > 2 ? argv[2] : "500", NULL, 10));
        const uint32_t kr_after_start = iwdg[0];
        iwdg_refresh();
        printf("watchdog_reset=%d\ncsr=0x%08X\npr=%u\nrlr=%u\nkr_start=0x%X\nkr=0x%X\n",
               (int)reset_cause_watchdog(), (unsigned)csr_after, (unsigned)iwdg[1], (unsigned)iwdg[2],
               (unsigned)kr_after_start, (unsigned)iwdg[0]);
        return 0;
    }
    crystal_starts = strcmp(scenario, "ok") == 0;
    pll_locks = strcmp(scenario, "no-crystal-no-pll") != 0;
    emulator = strcmp(scenario, "emulator") == 0;
    rcc[0] = emulator ? 0u : (RCC_CR_HSION | RCC_CR_HSIRDY); /* reset state: HSI on */
    const clock_config_t c = clock_init();
    printf("source=%d\nsysclk=%u\npclk1=%u\npclk2=%u\ntimer=%u\n", (int)c.source, (unsigned)c.sysclk_hz,
           (unsigned)c.pclk1_hz, (unsigned)c.pclk2_hz, (unsigned)c.apb1_timer_hz);
    printf("cr=0x%08X\npllcfgr=0x%08X\ncfgr=0x%08X\nacr=0x%08X\n", (unsigned)rcc[0], (unsigned)rcc[1],
           (unsigned)rcc[2], (unsigned)flash_if[0]);
    printf("accesses=%lu\nfirst_hsebyp=%ld\nfirst_hseon=%ld\n", accesses, first_hsebyp, first_hseon);
    return 0;
}
