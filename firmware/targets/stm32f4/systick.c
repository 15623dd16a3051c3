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

uint32_t systick_us(void)
{
    uint32_t ms;
    uint32_t count;
    do { /* re-read if the millisecond ticked meanwhile */
        ms = milliseconds;
        count = SYST_CVR;
    } while (ms != milliseconds);
    const uint32_t elapsed = (ticks_per_ms - 1u) - count; /* the counter counts down */
    return ms * 1000u + (elapsed * 1000u) / ticks_per_ms;
}
