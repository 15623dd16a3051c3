/* The native target's ports: each HAL port is a pair of file descriptors given on the command
 * line, non-blocking, with a bounded transmit buffer drained as the peer accepts bytes. */
#ifndef NATIVE_PORTS_H
#define NATIVE_PORTS_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "core/ring.h"
#include "hal.h"

#define NATIVE_TX_SIZE 8192u

typedef struct {
    int read_fd;  /* -1: none */
    int write_fd; /* -1: none */
    bool closed;  /* peer hung up, or never given */
    int saved_flags[2]; /* file status flags to restore at exit (stdio) */
    int keep_fd; /* pty slave kept open so the master never sees a hang-up; -1 if none */
    wmr_ring_t tx;
    uint32_t rx_dropped;
    uint8_t tx_storage[NATIVE_TX_SIZE];
} native_port_t;

/* Open a port from its command-line spec (see wmr-native --help). On failure returns false
 * with a message in err. */
bool native_port_open(native_port_t *port, const char *name, const char *spec, char *err,
                      size_t err_len);
void native_port_init_closed(native_port_t *port);
void native_port_close(native_port_t *port);

size_t native_port_read(native_port_t *port, uint8_t *buf, size_t max_len);
size_t native_port_write(native_port_t *port, const uint8_t *buf, size_t len);
void native_port_flush(native_port_t *port);
bool native_port_has_pending_tx(const native_port_t *port);

#endif
