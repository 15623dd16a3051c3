#include "expiry.h"

void wmr_expiry_init(wmr_expiry_t *expiry, uint32_t timeout_ticks)
{
    expiry->timeout_ticks = timeout_ticks;
    expiry->ticks_since_feed = 0u;
    expiry->fed = false;
}

void wmr_expiry_feed(wmr_expiry_t *expiry)
{
    expiry->ticks_since_feed = 0u;
    expiry->fed = true;
}

void wmr_expiry_expire(wmr_expiry_t *expiry)
{
    expiry->fed = false;
}

bool wmr_expiry_tick(wmr_expiry_t *expiry)
{
    if (expiry->ticks_since_feed < UINT32_MAX) {
        expiry->ticks_since_feed++;
    }
    return wmr_expiry_stale(expiry);
}

bool wmr_expiry_stale(const wmr_expiry_t *expiry)
{
    return !expiry->fed || expiry->ticks_since_feed >= expiry->timeout_ticks;
}
