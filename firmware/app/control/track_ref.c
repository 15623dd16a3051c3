#include "track_ref.h"

#include <math.h>

#include "paths.h"
#include "wmr_math.h"

static wmr_track_ref_t scaled(const wmr_path_point_t *p, float pos_scale, float vel_scale)
{
    wmr_track_ref_t r;
    r.x_ref = pos_scale * p->x;
    r.y_ref = pos_scale * p->y;
    r.x_ref_dot = vel_scale * p->x_dot;
    r.y_ref_dot = vel_scale * p->y_dot;
    r.psi_ref = wmr_atan2f(r.y_ref_dot, r.x_ref_dot);
    return r;
}

wmr_track_ref_t wmr_track_ref_eval(const wmr_track_path_t *cfg, float tau)
{
    wmr_track_ref_t r = {0.0f, 0.0f, 0.0f, 0.0f, 0.0f};
    switch (cfg->path) {
    case WMR_TRACK_PATH_CIRCLE:
    case WMR_TRACK_PATH_LEMNISCATE: {
        const wmr_path_t path = wmr_path_default(cfg->path == WMR_TRACK_PATH_CIRCLE
                                                     ? WMR_PATH_CIRCLE
                                                     : WMR_PATH_LEMNISCATE);
        const wmr_path_point_t p = wmr_path_eval(&path, cfg->rate * tau);
        r = scaled(&p, cfg->scale, cfg->scale * cfg->rate);
        break;
    }
    case WMR_TRACK_PATH_LINE: {
        wmr_path_t path = wmr_path_default(WMR_PATH_LINE);
        path.line_slope = cfg->slope;
        const wmr_path_point_t p = wmr_path_eval(&path, cfg->speed * tau);
        r = scaled(&p, 1.0f, cfg->speed);
        break;
    }
    case WMR_TRACK_PATH_STEP: {
        /* core/paths has the paper's fixed times and unit height; TRACK_START chooses both */
        float level = 0.0f;
        if (tau >= cfg->step_t2) {
            level = -cfg->scale;
        } else if (tau >= cfg->step_t1) {
            level = cfg->scale;
        }
        r.x_ref = cfg->speed * tau;
        r.y_ref = level;
        r.x_ref_dot = cfg->speed;
        r.y_ref_dot = 0.0f;
        r.psi_ref = wmr_atan2f(r.y_ref_dot, r.x_ref_dot);
        break;
    }
    default:
        break;
    }
    return r;
}
