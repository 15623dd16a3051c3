/* Until the PROPOSED controller is ported (proposed.h): not available, and a step that would
 * be called anyway commands a stop. */
#include "proposed.h"

#include <string.h>

bool wmr_proposed_available(void)
{
    return false;
}

void wmr_proposed_reset(wmr_proposed_state_t *state, const wmr_params_t *params)
{
    (void)params;
    memset(state, 0, sizeof *state);
}

void wmr_proposed_step(const wmr_proposed_state_t *state, const wmr_params_t *params,
                       const wmr_proposed_input_t *in, wmr_proposed_output_t *out)
{
    (void)state;
    (void)in;
    memset(out, 0, sizeof *out);
    out->kx = params->kx;
    out->ky = params->ky;
}

void wmr_proposed_update(wmr_proposed_state_t *state, const wmr_params_t *params,
                         const wmr_proposed_input_t *in, wmr_body_vel_t limited,
                         wmr_proposed_output_t *out)
{
    (void)state;
    (void)params;
    (void)in;
    (void)limited;
    (void)out;
}
