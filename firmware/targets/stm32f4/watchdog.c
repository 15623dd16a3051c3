/* The independent watchdog (RM0090 section 21) and the reset cause (RCC_CSR, section 7.3.21).
 *
 * Start: KR = 0xCCCC starts the LSI and the counter (at the reset prescaler /4 and reload
 * 0xFFF, 512 ms); KR = 0x5555 unlocks PR and RLR; PR and RLR are written once SR shows the
 * previous update done; KR = 0xAAAA reloads the counter. From then on every refresh is a KR =
 * 0xAAAA write; nothing can stop it. The period is the board file's watchdog timeout (or the
 * shorter one the application asks for) on the nominal 32 kHz LSI: the LSI is 17-47 kHz over
 * parts and temperature, so the real timeout is 0.68-1.88 times the nominal (docs/boards.md). */
#include "board.h"
#include "regs.h"
#include "target.h"

#define LSI_HZ 32000u
#define IWDG_MAX_RELOAD 4095u
#define IWDG_LONGEST_PRESCALER 6u /* 4 << 6 = 256: 8 ms per count, 32.8 s at most */
#define IWDG_BUSY_SPINS 100000u   /* an update takes ~5 LSI cycles; QEMU reads SR as 0 */

static bool watchdog_reset;
static bool running;
static uint32_t prescaler;
static uint32_t reload;

void reset_cause_latch(void)
{
    watchdog_reset = (RCC_CSR & RCC_CSR_IWDGRSTF) != 0u;
    RCC_CSR |= RCC_CSR_RMVF; /* clear the flags, so the next reset reports only itself */
}

bool reset_cause_watchdog(void)
{
    return watchdog_reset;
}

static void iwdg_wait_idle(void)
{
    for (uint32_t i = 0u; i < IWDG_BUSY_SPINS && (IWDG_SR & IWDG_SR_BUSY) != 0u; i++) {
    }
}

static void iwdg_configure(uint32_t pr, uint32_t rlr)
{
    IWDG_KR = IWDG_KEY_UNLOCK;
    iwdg_wait_idle();
    IWDG_PR = pr;
    IWDG_RLR = rlr;
    iwdg_wait_idle();
    IWDG_KR = IWDG_KEY_RELOAD;
}

void iwdg_start(uint32_t timeout_ms)
{
    if (timeout_ms > BOARD_WATCHDOG_TIMEOUT_MS) {
        timeout_ms = BOARD_WATCHDOG_TIMEOUT_MS;
    }
    /* the smallest prescaler 4 << pr whose 12-bit reload holds the timeout */
    uint32_t pr = 0u;
    uint32_t rlr = (timeout_ms * (LSI_HZ / 1000u)) / 4u;
    while (rlr > IWDG_MAX_RELOAD && pr < IWDG_LONGEST_PRESCALER) {
        pr++;
        rlr = (timeout_ms * (LSI_HZ / 1000u)) / (4u << pr);
    }
    if (rlr > IWDG_MAX_RELOAD) {
        rlr = IWDG_MAX_RELOAD;
    }
    if (rlr == 0u) {
        rlr = 1u;
    }
    DBGMCU_APB1_FZ |= DBGMCU_APB1_FZ_IWDG_STOP; /* a halted debugger does not trip it */
    IWDG_KR = IWDG_KEY_START;                   /* starts the LSI and the watchdog */
    iwdg_configure(pr, rlr);
    prescaler = pr;
    reload = rlr;
    running = true;
}

void iwdg_refresh(void)
{
    IWDG_KR = IWDG_KEY_RELOAD;
}

void iwdg_stretch(void)
{
    if (running) {
        iwdg_configure(IWDG_LONGEST_PRESCALER, IWDG_MAX_RELOAD);
    }
}

void iwdg_restore(void)
{
    if (running) {
        iwdg_configure(prescaler, reload);
    }
}
