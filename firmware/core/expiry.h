/* Command expiry: a watchdog on the motion command, counted in firmware ticks (never wall time,
 * so lockstep runs faster than real time keep their meaning). After wmr_expiry_feed the command
 * stays fresh for timeout_ticks calls of wmr_expiry_tick; the call that reaches timeout_ticks
 * reports it stale. Before the first feed the command is stale. The count saturates, so a robot
 * left alone for years stays stale. timeout_ticks 0 makes every command stale at once. */
#ifndef WMR_EXPIRY_H
#define WMR_EXPIRY_H

#include <stdbool.h>
#include <stdint.h>

typedef struct {
    uint32_t timeout_ticks;
    uint32_t ticks_since_feed;
    bool fed; /* a command has arrived since init */
} wmr_expiry_t;

void wmr_expiry_init(wmr_expiry_t *expiry, uint32_t timeout_ticks);

/* A fresh motion command arrived. */
void wmr_expiry_feed(wmr_expiry_t *expiry);

/* Force stale now (ESTOP, mode change). */
void wmr_expiry_expire(wmr_expiry_t *expiry);

/* One firmware tick passed. Returns wmr_expiry_stale() after counting it. */
bool wmr_expiry_tick(wmr_expiry_t *expiry);

/* True when the last motion command is too old (or none came yet). */
bool wmr_expiry_stale(const wmr_expiry_t *expiry);

#endif
