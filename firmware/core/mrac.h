/* Place for the MRAC update (the controller issue; not implemented yet).
 *
 * The update belongs in core/mrac.c as a pure function over an explicit state struct, in the
 * style of the other core modules, e.g.
 *
 *     typedef struct { float theta_hat[6]; ... } wmr_mrac_state_t;
 *     wmr_body_vel_t wmr_mrac_step(wmr_mrac_state_t *state, const wmr_mrac_params_t *params,
 *                                  wmr_body_vel_t reference, wmr_body_vel_t measured, float dt);
 *
 * with the robustness terms the controller issue settles (sigma-modification, projection, dead
 * zone; /work/shared/references.md "MRAC robustness"). Its Python reference and the equivalence
 * test come with it. */
#ifndef WMR_MRAC_H
#define WMR_MRAC_H

#endif
