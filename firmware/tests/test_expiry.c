#include <stdint.h>

#include "check.h"
#include "expiry.h"

void test_expiry(void)
{
    wmr_expiry_t e;
    wmr_expiry_init(&e, 5u); /* 0.5 s at 10 Hz */
    CHECK(wmr_expiry_stale(&e));  /* no command yet */
    CHECK(wmr_expiry_tick(&e));

    wmr_expiry_feed(&e);
    CHECK(!wmr_expiry_stale(&e));
    for (int i = 1; i < 5; i++) {
        CHECK(!wmr_expiry_tick(&e)); /* ticks 1..4 after the command: fresh */
    }
    CHECK(wmr_expiry_tick(&e)); /* the 5th: stale */
    CHECK(wmr_expiry_tick(&e));

    wmr_expiry_feed(&e); /* a new command revives it */
    CHECK(!wmr_expiry_tick(&e));
    wmr_expiry_expire(&e); /* ESTOP */
    CHECK(wmr_expiry_stale(&e));
    CHECK(wmr_expiry_tick(&e));

    /* The count saturates instead of wrapping back to "fresh". */
    wmr_expiry_feed(&e);
    e.ticks_since_feed = UINT32_MAX - 1u;
    CHECK(wmr_expiry_tick(&e));
    CHECK(e.ticks_since_feed == UINT32_MAX);
    CHECK(wmr_expiry_tick(&e));
    CHECK(e.ticks_since_feed == UINT32_MAX);

    /* Timeout 0: every command is stale at once. */
    wmr_expiry_init(&e, 0u);
    wmr_expiry_feed(&e);
    CHECK(wmr_expiry_stale(&e));
}
