/* The streamed reference (TRACK_START path STREAMED): a bounded FIFO of REF_POSES samples and
 * its linear interpolation at the path time tau (docs/firmware-app.md, "Streamed reference").
 *
 * Batches arrive in order by first_index; first_index 0 starts a new stream (the buffer is
 * cleared). A batch is taken whole or refused: REF_SEQUENCE when first_index does not follow the
 * last sample stored, REF_OVERFLOW when it does not fit (the host resends later), BAD_RANGE when
 * a value is not finite or the times do not increase. Samples the path time has passed are
 * dropped to make room (tau never goes back). The Python twin (host/wmrfil/fil/
 * reference_firmware.py, RefBuffer) follows the same rules with the same capacity. */
#ifndef WMR_REFBUF_H
#define WMR_REFBUF_H

#include <stdbool.h>
#include <stdint.h>

#include "wmr_messages.h"

/* Samples stored: the host streams REF_AHEAD (host/wmrfil/track.py, 40) samples ahead of the
 * path time, so at most REF_AHEAD plus the pair in use are held; 64 leaves a batch (11) and more
 * to spare (tests/firmware/test_budget.py checks the relation), in 1,280 bytes. */
#define WMR_REFBUF_CAPACITY 64u

typedef struct {
    wmr_ref_sample_t samples[WMR_REFBUF_CAPACITY];
    uint16_t head;       /* index of the oldest stored sample */
    uint16_t count;      /* samples stored */
    uint32_t next_index; /* stream index the next batch must start at */
    bool final;          /* the last sample of the path is stored (or was consumed) */
    bool any;            /* a sample was ever stored since the stream started */
    wmr_ref_sample_t last; /* the newest sample (kept when consumed, for a hold) */
} wmr_refbuf_t;

typedef enum {
    WMR_REF_OK = 0,       /* tau lies within the stored samples (or before the first) */
    WMR_REF_UNDERRUN = 1, /* tau is past the newest sample and more are to come */
    WMR_REF_ENDED = 2,    /* tau is at or past the final sample */
    WMR_REF_EMPTY = 3     /* nothing was ever stored */
} wmr_ref_status_t;

void wmr_refbuf_reset(wmr_refbuf_t *buf);

/* Store a batch. Returns WMR_ERROR_CODE_OK or the NACK code; *bad_sample gets the offending
 * sample's position in the batch for BAD_RANGE (else 0). */
wmr_error_code_t wmr_refbuf_push(wmr_refbuf_t *buf, const wmr_ref_poses_t *batch,
                                 uint8_t *bad_sample);

/* The reference at path time tau, linearly interpolated between the two stored samples around
 * it (position and velocity alike). Before the first sample: the first sample. Past the newest
 * (UNDERRUN, ENDED): the newest sample's position with zero velocity (a hold). Drops samples
 * older than the pair in use. */
wmr_ref_status_t wmr_refbuf_sample(wmr_refbuf_t *buf, float tau, wmr_ref_sample_t *out);

/* Free places for samples. */
uint16_t wmr_refbuf_free(const wmr_refbuf_t *buf);

#endif
