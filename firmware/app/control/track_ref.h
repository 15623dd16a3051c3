/* The reference of TRACK_START for the on-board paths: the paper's unit paths of core/paths
 * (eq. 44-47) scaled and time-warped as protocol/wmr.toml's PathKind says:
 *
 *   CIRCLE      scale (cos(rate t), sin(rate t))
 *   LEMNISCATE  scale (sin(rate t) cos(rate t), 0.5 cos(rate t) - 0.5)
 *   LINE        (speed t, slope speed t)
 *   STEP        (speed t, 0 before step_t1, scale until step_t2, -scale after); the jumps are
 *               not fed forward (as in core/paths)
 *
 * Velocities follow by the chain rule; psi is atan2 of the scaled velocity. */
#ifndef WMR_TRACK_REF_H
#define WMR_TRACK_REF_H

#include <stdint.h>

/* The path fields of TRACK_START. This header does not include wmr_messages.h: the generated
 * wmr_path_kind_t (protocol) and core/paths.h's wmr_path_kind_t clash in one translation unit.
 * path takes the protocol's PathKind codes (CIRCLE 0, LEMNISCATE 1, LINE 2, STEP 3, STREAMED 4). */
typedef struct {
    uint8_t path;
    float scale, rate, speed, slope, step_t1, step_t2;
} wmr_track_path_t;

#define WMR_TRACK_PATH_CIRCLE 0u
#define WMR_TRACK_PATH_LEMNISCATE 1u
#define WMR_TRACK_PATH_LINE 2u
#define WMR_TRACK_PATH_STEP 3u

typedef struct {
    float x_ref, y_ref;         /* m, the reference of the point h */
    float x_ref_dot, y_ref_dot; /* m/s */
    float psi_ref;              /* rad, atan2(y_ref_dot, x_ref_dot) */
} wmr_track_ref_t;

/* The reference of an on-board path (path CIRCLE .. STEP) at path time tau. STREAMED or an
 * unknown kind gives the origin at rest. */
wmr_track_ref_t wmr_track_ref_eval(const wmr_track_path_t *cfg, float tau);

#endif
