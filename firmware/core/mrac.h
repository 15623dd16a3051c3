/* The MRAC augmentation of the point-h kinematic law (paper eq. 18-40), exactly the discrete
 * update of docs/controller.md ("MRAC: the exact discrete update") and of its Python reference
 * host/wmrfil/controllers/mrac.py (MracState.step):
 *
 *   z = h - h_ref;  u_a = beta1 z + beta2 r                     (adaptive term, old betas)
 *   first step: h_m = h
 *   e = h - h_m;  g = P e;  dead zone: g = 0 while |e| < dead_zone_m;  normalise: g /= 1 + z.z + r.r
 *   beta1 += Ts (-gamma_w g z^T - s beta1);  beta2 += Ts (-gamma_r g r^T - s beta2)
 *                                                (s = sigma under sigma-modification, else 0)
 *   projection: every entry of beta1, beta2 clipped to [-beta_max, beta_max]
 *   h_m += Ts (r + A_m (h_m - h_ref) + hedge)     (hedge left out when params->hedge is false)
 *
 * h, h_ref: measured and reference point h (world frame, m); r = h_ref' (m/s); hedge = J(psi) times
 * the velocity the limiter removed (m/s). All matrices 2x2, row-major [row][column]. */
#ifndef WMR_MRAC_H
#define WMR_MRAC_H

#include <stdbool.h>

typedef struct {
    float x;
    float y;
} wmr_vec2_t;

typedef enum {
    WMR_MRAC_OFF = 0,        /* the paper's pure law */
    WMR_MRAC_SIGMA = 1,      /* sigma-modification (leakage) */
    WMR_MRAC_PROJECTION = 2  /* projection of every entry onto [-beta_max, beta_max] */
} wmr_mrac_mode_t;

typedef struct {
    float a_m[2][2];  /* reference model A_m = -K_lqr (1/s) */
    float p[2][2];    /* Lyapunov P: A_m^T P + P A_m = -Q */
    float gamma_w;    /* adaptation rate of beta1, >= 0 */
    float gamma_r;    /* adaptation rate of beta2, >= 0 */
    float sigma;      /* 1/s, leakage under WMR_MRAC_SIGMA, >= 0 */
    float beta_max;   /* projection box, > 0 */
    wmr_mrac_mode_t mode;
    bool normalise;   /* divide the update by 1 + |z|^2 + |r|^2 */
    bool hedge;       /* move the reference model by the limiter's shortfall */
    bool exact_feedforward; /* model kept as its offset from the path: its feed-forward is the
                               path's displacement over the period, not ts r (docs/model.md) */
    float dead_zone_m; /* m, >= 0: no gradient term while |e| < it (the leakage still runs); 0 = the
                        * paper's update (improved controller: ProposedOptions.dead_zone_m) */
} wmr_mrac_params_t;

typedef struct {
    float beta1[2][2];
    float beta2[2][2];
    wmr_vec2_t h_m;   /* reference model point */
    bool started;     /* false until the first step sets h_m = h */
    wmr_vec2_t offset; /* h_m - h_ref, the model's state under exact_feedforward */
} wmr_mrac_state_t;

/* betas 0, not started. */
void wmr_mrac_reset(wmr_mrac_state_t *state);

/* The defaults of the Python reference (MracGains()), from generated/mrac_constants.h; the dead
 * zone from generated/proposed_options.h (the paper's 0, or the improved controller's). */
void wmr_mrac_default_params(wmr_mrac_params_t *params);

/* True when every constant is finite, the rates, sigma and the dead zone >= 0, beta_max > 0, the
 * mode known. */
bool wmr_mrac_params_valid(const wmr_mrac_params_t *params);

/* u_a = beta1 z + beta2 r (eq. 25), a world-frame velocity of h. */
wmr_vec2_t wmr_mrac_adaptive_term(const wmr_mrac_state_t *state, wmr_vec2_t z, wmr_vec2_t r);

/* One control period of ts seconds (the update above); returns e = h - h_m the update used. */
wmr_vec2_t wmr_mrac_step(wmr_mrac_state_t *state, const wmr_mrac_params_t *params, wmr_vec2_t h,
                         wmr_vec2_t h_ref, wmr_vec2_t r, wmr_vec2_t hedge, float ts);

/* (|beta1|_F^2 + |beta2|_F^2)^(1/2), the diagnostic beta_norm. */
float wmr_mrac_beta_norm(const wmr_mrac_state_t *state);

/* True under WMR_MRAC_PROJECTION when an entry of beta1 or beta2 sits on the box (the bound acts). */
bool wmr_mrac_at_bound(const wmr_mrac_state_t *state, const wmr_mrac_params_t *params);

/* True when every beta and h_m are finite. */
bool wmr_mrac_state_finite(const wmr_mrac_state_t *state);

#endif
