/* A bounded single-producer single-consumer byte ring, safe between one interrupt handler and
 * the main loop on a single core without locks: the producer only writes head, the consumer only
 * writes tail, both are free-running 32-bit counters (atomic loads and stores on Cortex-M), and
 * the storage is accessed through volatile so no byte store moves past the index store.
 * The storage size is a power of two between 2 and 2^15 bytes, owned by the caller. */
#ifndef WMR_RING_H
#define WMR_RING_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

typedef struct {
    volatile uint8_t *storage;
    uint32_t mask;          /* size - 1 */
    volatile uint32_t head; /* total bytes ever put (producer) */
    volatile uint32_t tail; /* total bytes ever taken (consumer) */
} wmr_ring_t;

#define WMR_RING_MAX_SIZE 32768u

/* False (and the ring left unusable, size 0) when size is not a power of two in range. */
bool wmr_ring_init(wmr_ring_t *ring, volatile uint8_t *storage, size_t size);

size_t wmr_ring_capacity(const wmr_ring_t *ring);
size_t wmr_ring_used(const wmr_ring_t *ring);
size_t wmr_ring_free(const wmr_ring_t *ring);

/* Producer side. put returns false when full (the byte is dropped). */
bool wmr_ring_put(wmr_ring_t *ring, uint8_t byte);
size_t wmr_ring_write(wmr_ring_t *ring, const uint8_t *bytes, size_t len);

/* Consumer side. get returns false when empty. */
bool wmr_ring_get(wmr_ring_t *ring, uint8_t *byte);
size_t wmr_ring_read(wmr_ring_t *ring, uint8_t *bytes, size_t max_len);

/* Consumer side, in two steps: copy up to max_len bytes without taking them, then drop the
 * first n (n larger than what is held drops everything held). */
size_t wmr_ring_peek(const wmr_ring_t *ring, uint8_t *bytes, size_t max_len);
void wmr_ring_skip(wmr_ring_t *ring, size_t n);

#endif
