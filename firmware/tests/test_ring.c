#include <stdint.h>

#include "check.h"
#include "ring.h"

void test_ring(void)
{
    static uint8_t storage[16];
    wmr_ring_t ring;

    CHECK(!wmr_ring_init(&ring, storage, 0u));
    CHECK(!wmr_ring_init(&ring, storage, 1u));
    CHECK(!wmr_ring_init(&ring, storage, 12u));
    CHECK(!wmr_ring_init(&ring, NULL, 16u));
    CHECK(!wmr_ring_init(&ring, storage, 65536u));
    CHECK(wmr_ring_capacity(&ring) == 0u);
    CHECK(!wmr_ring_put(&ring, 1u)); /* an unusable ring refuses everything */

    CHECK(wmr_ring_init(&ring, storage, sizeof storage));
    CHECK(wmr_ring_capacity(&ring) == 16u);
    CHECK(wmr_ring_used(&ring) == 0u);
    uint8_t byte = 0u;
    CHECK(!wmr_ring_get(&ring, &byte));

    /* Fill to capacity; the 17th byte is refused. */
    for (unsigned i = 0u; i < 16u; i++) {
        CHECK(wmr_ring_put(&ring, (uint8_t)i));
    }
    CHECK(!wmr_ring_put(&ring, 99u));
    CHECK(wmr_ring_free(&ring) == 0u);
    CHECK(wmr_ring_get(&ring, &byte) && byte == 0u);
    CHECK(wmr_ring_put(&ring, 16u));

    /* FIFO order across the end of the storage. */
    uint8_t out[32];
    CHECK(wmr_ring_read(&ring, out, sizeof out) == 16u);
    int ordered = 1;
    for (unsigned i = 0u; i < 16u; i++) {
        ordered &= out[i] == (uint8_t)(i + 1u);
    }
    CHECK(ordered);

    /* The free-running counters wrap at 2^32 without losing a byte. */
    ring.head = UINT32_MAX - 5u;
    ring.tail = UINT32_MAX - 5u;
    const uint8_t msg[10] = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10};
    CHECK(wmr_ring_write(&ring, msg, sizeof msg) == 10u);
    CHECK(wmr_ring_used(&ring) == 10u);
    CHECK(wmr_ring_peek(&ring, out, 4u) == 4u && out[0] == 1u && out[3] == 4u);
    CHECK(wmr_ring_used(&ring) == 10u);
    wmr_ring_skip(&ring, 3u);
    CHECK(wmr_ring_get(&ring, &byte) && byte == 4u);
    CHECK(wmr_ring_read(&ring, out, sizeof out) == 6u && out[5] == 10u);
    wmr_ring_skip(&ring, 100u);
    CHECK(wmr_ring_used(&ring) == 0u);

    /* A partial write reports how much fitted. */
    static const uint8_t big[20] = {0};
    CHECK(wmr_ring_write(&ring, big, sizeof big) == 16u);
}
