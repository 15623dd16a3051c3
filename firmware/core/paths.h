/* On-board generation of the paper's reference paths (eq. 44-47), as functions of time t (s):
 *
 *   circle      (cos t, sin t)
 *   lemniscate  (sin t cos t, 0.5 cos t - 0.5)
 *   line        (t, m t), slope m (the paper uses m = 1)
 *   step        x = t;  y = 0 for t < 35, 1 for 35 <= t < 65, -1 for t >= 65
 *
 * Each evaluation gives the position, its first and second time derivatives and the path
 * heading psi_ref = atan2(y_ref_dot, x_ref_dot). For the step the derivatives of y are 0: the jumps
 * are not fed forward (the law's error term handles them). */
#ifndef WMR_PATHS_H
#define WMR_PATHS_H

typedef enum {
    WMR_PATH_CIRCLE = 0,
    WMR_PATH_LEMNISCATE = 1,
    WMR_PATH_LINE = 2,
    WMR_PATH_STEP = 3
} wmr_path_kind_t;

#define WMR_PATH_KIND_COUNT 4

#define WMR_PATH_LINE_SLOPE_DEFAULT 1.0f
#define WMR_PATH_STEP_UP_TIME 35.0f   /* s: y goes 0 -> 1 */
#define WMR_PATH_STEP_DOWN_TIME 65.0f /* s: y goes 1 -> -1 */

typedef struct {
    wmr_path_kind_t kind;
    float line_slope; /* only for WMR_PATH_LINE */
} wmr_path_t;

typedef struct {
    float x, y;           /* m */
    float x_dot, y_dot;   /* m/s */
    float x_ddot, y_ddot; /* m/s^2 */
    float psi;            /* rad, atan2(y_dot, x_dot) */
} wmr_path_point_t;

/* A path of the given kind with the default parameters. */
wmr_path_t wmr_path_default(wmr_path_kind_t kind);

/* Evaluate the path at time t. An unknown kind gives the origin at rest (all zero). */
wmr_path_point_t wmr_path_eval(const wmr_path_t *path, float t);

#endif
