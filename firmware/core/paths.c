#include "paths.h"

#include <math.h>

#include "wmr_math.h"

wmr_path_t wmr_path_default(wmr_path_kind_t kind)
{
    wmr_path_t path;
    path.kind = kind;
    path.line_slope = WMR_PATH_LINE_SLOPE_DEFAULT;
    return path;
}

static wmr_path_point_t circle(float t)
{
    float s;
    float c;
    wmr_sincosf(t, &s, &c);
    wmr_path_point_t p = {c, s, -s, c, -c, -s, 0.0f};
    return p;
}

static wmr_path_point_t lemniscate(float t)
{
    /* x = sin t cos t = sin(2t) / 2, y = (cos t - 1) / 2 */
    float s;
    float c;
    wmr_sincosf(t, &s, &c);
    float s2;
    float c2;
    wmr_sincosf(2.0f * t, &s2, &c2);
    wmr_path_point_t p = {0.5f * s2, 0.5f * c - 0.5f, c2, -0.5f * s, -2.0f * s2, -0.5f * c, 0.0f};
    return p;
}

static wmr_path_point_t line(float t, float slope)
{
    wmr_path_point_t p = {t, slope * t, 1.0f, slope, 0.0f, 0.0f, 0.0f};
    return p;
}

static wmr_path_point_t step(float t)
{
    float y = 0.0f;
    if (t >= WMR_PATH_STEP_DOWN_TIME) {
        y = -1.0f;
    } else if (t >= WMR_PATH_STEP_UP_TIME) {
        y = 1.0f;
    }
    wmr_path_point_t p = {t, y, 1.0f, 0.0f, 0.0f, 0.0f, 0.0f};
    return p;
}

wmr_path_point_t wmr_path_eval(const wmr_path_t *path, float t)
{
    wmr_path_point_t p = {0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f};
    switch (path->kind) {
    case WMR_PATH_CIRCLE:
        p = circle(t);
        break;
    case WMR_PATH_LEMNISCATE:
        p = lemniscate(t);
        break;
    case WMR_PATH_LINE:
        p = line(t, path->line_slope);
        break;
    case WMR_PATH_STEP:
        p = step(t);
        break;
    default:
        return p;
    }
    p.psi = wmr_atan2f(p.y_dot, p.x_dot);
    return p;
}
