/* SysTick at 1 kHz from the core clock: a millisecond counter plus the sub-millisecond count. */
#include "regs.h"
#include "target.h"

static volatile uint32_t milliseconds;
static uint32_t ticks_per_ms;

void systick_init(uint32_t hclk_hz)
{
    ticks_per_ms = hclk_hz / 1000u;
    SYST_RVR = ticks_per_ms - 1u;
    SYST_CVR = 0u;
    SYST_CSR = SYST_CSR_CLKSOURCE_CPU | SYST_CSR_TICKINT | SYST_CSR_ENABLE;
}

void SysTick_Handler(void)
{
    milliseconds++;
}

uint32_t systick_ms(void)
{
    return milliseconds;
}

static uint64_t last_reading; /* ms * ticks_per_ms + elapsed of the last systick_read */

/* A consistent (milliseconds, ticks into the millisecond) pair, for thread context only.
 * The SysTick interrupt may be pending, not yet taken, when the counter has already reloaded
 * (a few cycles on silicon): then the count belongs to the next millisecond. Under QEMU the
 * counter even wraps before the pending bit is set (its timer computes the count from the
 * clock; the reload callback runs later), so a reading that falls less than one millisecond
 * behind the previous one is also taken as an unseen wrap. Both were seen as time running
 * backwards before these checks. */
static void systick_read(uint32_t *ms_out, uint32_t *elapsed_out)
{
    uint32_t ms;
    uint32_t count;
    bool pending;
    do {
        ms = milliseconds;
        count = SYST_CVR;
        pending = (SCB_ICSR & SCB_ICSR_PENDSTSET) != 0u;
    } while (ms != milliseconds);
    /* pending with a count near the reload value: it was read after the wrap */
    if (pending && count > ticks_per_ms / 2u) {
        ms++;
    }
    const uint32_t elapsed = (ticks_per_ms - 1u) - count; /* the counter counts down */
    uint64_t reading = (uint64_t)ms * ticks_per_ms + elapsed;
    if (reading < last_reading && last_reading - reading < ticks_per_ms) {
        ms++;
        reading += ticks_per_ms;
    }
    last_reading = reading;
    *ms_out = ms;
    *elapsed_out = elapsed;
}

uint32_t systick_us(void)
{
    uint32_t ms;
    uint32_t elapsed;
    systick_read(&ms, &elapsed);
    return ms * 1000u + (elapsed * 1000u) / ticks_per_ms;
}

uint32_t systick_cycles(void)
{
    uint32_t ms;
    uint32_t elapsed;
    systick_read(&ms, &elapsed);
    return ms * ticks_per_ms + elapsed; /* modulo 2^32, consistently */
}
