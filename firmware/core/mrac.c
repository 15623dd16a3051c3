#include "mrac.h"

#include <math.h>
#include <string.h>

#include "proposed_options.h" /* first: an improved build's exact feed-forward default */
#include "mrac_constants.h"

void wmr_mrac_reset(wmr_mrac_state_t *state)
{
    memset(state, 0, sizeof *state);
    state->started = false;
}

void wmr_mrac_default_params(wmr_mrac_params_t *params)
{
    const wmr_mrac_params_t defaults = {
        WMR_MRAC_DEFAULT_A_M, WMR_MRAC_DEFAULT_P, WMR_MRAC_DEFAULT_GAMMA_W,
        WMR_MRAC_DEFAULT_GAMMA_R, WMR_MRAC_DEFAULT_SIGMA, WMR_MRAC_DEFAULT_BETA_MAX,
        (wmr_mrac_mode_t)WMR_MRAC_DEFAULT_MODE, WMR_MRAC_DEFAULT_NORMALISE != 0,
        WMR_MRAC_DEFAULT_HEDGE != 0, WMR_MRAC_DEFAULT_EXACT_FEEDFORWARD != 0,
        WMR_PROPOSED_DEFAULT_DEAD_ZONE_M,
    };
    *params = defaults;
}

bool wmr_mrac_params_valid(const wmr_mrac_params_t *params)
{
    for (int i = 0; i < 2; i++) {
        for (int j = 0; j < 2; j++) {
            if (!isfinite(params->a_m[i][j]) || !isfinite(params->p[i][j])) {
                return false;
            }
        }
    }
    const bool mode_known = params->mode == WMR_MRAC_OFF || params->mode == WMR_MRAC_SIGMA ||
                            params->mode == WMR_MRAC_PROJECTION;
    return mode_known && isfinite(params->gamma_w) && params->gamma_w >= 0.0f &&
           isfinite(params->gamma_r) && params->gamma_r >= 0.0f && isfinite(params->sigma) &&
           params->sigma >= 0.0f && isfinite(params->beta_max) && params->beta_max > 0.0f &&
           isfinite(params->dead_zone_m) && params->dead_zone_m >= 0.0f;
}

static wmr_vec2_t mat_vec(const float m[2][2], wmr_vec2_t v)
{
    const wmr_vec2_t out = {m[0][0] * v.x + m[0][1] * v.y, m[1][0] * v.x + m[1][1] * v.y};
    return out;
}

wmr_vec2_t wmr_mrac_adaptive_term(const wmr_mrac_state_t *state, wmr_vec2_t z, wmr_vec2_t r)
{
    const wmr_vec2_t a = mat_vec(state->beta1, z);
    const wmr_vec2_t b = mat_vec(state->beta2, r);
    const wmr_vec2_t out = {a.x + b.x, a.y + b.y};
    return out;
}

static float clip(float v, float limit)
{
    return v > limit ? limit : (v < -limit ? -limit : v);
}

/* beta += ts (-gamma g v^T - leak beta), then the projection when asked. */
static void update_beta(float beta[2][2], float gamma, wmr_vec2_t g, wmr_vec2_t v, float leak,
                        float ts, bool project, float beta_max)
{
    const float gv[2] = {g.x, g.y};
    const float vv[2] = {v.x, v.y};
    for (int i = 0; i < 2; i++) {
        for (int j = 0; j < 2; j++) {
            float b = beta[i][j] + ts * (-gamma * gv[i] * vv[j] - leak * beta[i][j]);
            beta[i][j] = project ? clip(b, beta_max) : b;
        }
    }
}

wmr_vec2_t wmr_mrac_step(wmr_mrac_state_t *state, const wmr_mrac_params_t *params, wmr_vec2_t h,
                         wmr_vec2_t h_ref, wmr_vec2_t r, wmr_vec2_t hedge, float ts)
{
    if (params->exact_feedforward) {
        if (!state->started) {
            state->offset.x = h.x - h_ref.x;
            state->offset.y = h.y - h_ref.y;
        }
        state->h_m.x = h_ref.x + state->offset.x;
        state->h_m.y = h_ref.y + state->offset.y;
    }
    if (!state->started) {
        state->h_m = h;
        state->started = true;
    }
    const wmr_vec2_t z = {h.x - h_ref.x, h.y - h_ref.y};
    const wmr_vec2_t e = {h.x - state->h_m.x, h.y - state->h_m.y};
    wmr_vec2_t g = mat_vec(params->p, e);
    const float dz = params->dead_zone_m;
    if (dz > 0.0f && e.x * e.x + e.y * e.y < dz * dz) { /* |e| < dead zone, without a square root */
        g.x = 0.0f;
        g.y = 0.0f;
    }
    if (params->normalise) {
        const float m2 = 1.0f + z.x * z.x + z.y * z.y + r.x * r.x + r.y * r.y;
        g.x /= m2;
        g.y /= m2;
    }
    const float leak = (params->mode == WMR_MRAC_SIGMA) ? params->sigma : 0.0f;
    const bool project = params->mode == WMR_MRAC_PROJECTION;
    update_beta(state->beta1, params->gamma_w, g, z, leak, ts, project, params->beta_max);
    update_beta(state->beta2, params->gamma_r, g, r, leak, ts, project, params->beta_max);
    const wmr_vec2_t model_error = {state->h_m.x - h_ref.x, state->h_m.y - h_ref.y};
    wmr_vec2_t pull = mat_vec(params->a_m, model_error);
    if (params->hedge) {
        pull.x += hedge.x;
        pull.y += hedge.y;
    }
    if (params->exact_feedforward) { /* h_m is rebuilt on the next step's path point */
        state->offset.x = model_error.x + ts * pull.x;
        state->offset.y = model_error.y + ts * pull.y;
    } else {
        state->h_m.x += ts * (r.x + pull.x);
        state->h_m.y += ts * (r.y + pull.y);
    }
    return e;
}

float wmr_mrac_beta_norm(const wmr_mrac_state_t *state)
{
    float sum = 0.0f;
    for (int i = 0; i < 2; i++) {
        for (int j = 0; j < 2; j++) {
            sum += state->beta1[i][j] * state->beta1[i][j] + state->beta2[i][j] * state->beta2[i][j];
        }
    }
    return sqrtf(sum);
}

bool wmr_mrac_at_bound(const wmr_mrac_state_t *state, const wmr_mrac_params_t *params)
{
    if (params->mode != WMR_MRAC_PROJECTION) {
        return false;
    }
    bool at = false;
    for (int i = 0; i < 2; i++) {
        for (int j = 0; j < 2; j++) {
            at = at || fabsf(state->beta1[i][j]) >= params->beta_max ||
                 fabsf(state->beta2[i][j]) >= params->beta_max;
        }
    }
    return at;
}

bool wmr_mrac_state_finite(const wmr_mrac_state_t *state)
{
    bool ok = isfinite(state->h_m.x) && isfinite(state->h_m.y) && isfinite(state->offset.x) &&
              isfinite(state->offset.y);
    for (int i = 0; i < 2; i++) {
        for (int j = 0; j < 2; j++) {
            ok = ok && isfinite(state->beta1[i][j]) && isfinite(state->beta2[i][j]);
        }
    }
    return ok;
}
