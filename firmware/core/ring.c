#include "ring.h"

bool wmr_ring_init(wmr_ring_t *ring, volatile uint8_t *storage, size_t size)
{
    ring->head = 0u;
    ring->tail = 0u;
    const bool power_of_two = size >= 2u && (size & (size - 1u)) == 0u;
    if (storage == NULL || !power_of_two || size > WMR_RING_MAX_SIZE) {
        ring->storage = NULL;
        ring->mask = 0u;
        return false;
    }
    ring->storage = storage;
    ring->mask = (uint32_t)(size - 1u);
    return true;
}

size_t wmr_ring_capacity(const wmr_ring_t *ring)
{
    return ring->storage == NULL ? 0u : (size_t)ring->mask + 1u;
}

size_t wmr_ring_used(const wmr_ring_t *ring)
{
    return (size_t)(ring->head - ring->tail);
}

size_t wmr_ring_free(const wmr_ring_t *ring)
{
    return wmr_ring_capacity(ring) - wmr_ring_used(ring);
}

bool wmr_ring_put(wmr_ring_t *ring, uint8_t byte)
{
    const uint32_t head = ring->head;
    if (ring->storage == NULL || head - ring->tail > ring->mask) {
        return false;
    }
    ring->storage[head & ring->mask] = byte;
    ring->head = head + 1u;
    return true;
}

size_t wmr_ring_write(wmr_ring_t *ring, const uint8_t *bytes, size_t len)
{
    size_t n = 0u;
    while (n < len && wmr_ring_put(ring, bytes[n])) {
        n++;
    }
    return n;
}

bool wmr_ring_get(wmr_ring_t *ring, uint8_t *byte)
{
    const uint32_t tail = ring->tail;
    if (ring->storage == NULL || ring->head == tail) {
        return false;
    }
    *byte = ring->storage[tail & ring->mask];
    ring->tail = tail + 1u;
    return true;
}

size_t wmr_ring_read(wmr_ring_t *ring, uint8_t *bytes, size_t max_len)
{
    size_t n = 0u;
    while (n < max_len && wmr_ring_get(ring, &bytes[n])) {
        n++;
    }
    return n;
}

size_t wmr_ring_peek(const wmr_ring_t *ring, uint8_t *bytes, size_t max_len)
{
    const uint32_t tail = ring->tail;
    const size_t used = (size_t)(ring->head - tail);
    const size_t n = used < max_len ? used : max_len;
    for (size_t i = 0u; i < n; i++) {
        bytes[i] = ring->storage[(tail + (uint32_t)i) & ring->mask];
    }
    return n;
}

void wmr_ring_skip(wmr_ring_t *ring, size_t n)
{
    const size_t used = wmr_ring_used(ring);
    ring->tail += (uint32_t)(n < used ? n : used);
}
