/* Place for the gain MLP (issue 5, "Export"; not implemented yet).
 *
 * `host-tool export` writes firmware/generated/gain_mlp.h: the quantised weights as const arrays
 * (so they live in flash), the input normalisation and the gain range. The inference that reads
 * them belongs in core/nn_gains.c and is declared here, so the application depends on this
 * header only and never on the generated one:
 *
 *     #include "gain_mlp.h"          (generated: GAIN_MLP_N_INPUTS, GAIN_MLP_N_OUTPUTS, ...)
 *     void wmr_nn_gains_infer(const float inputs[GAIN_MLP_N_INPUTS],
 *                             float gains[GAIN_MLP_N_OUTPUTS]);
 *
 * Rules for whoever fills this in: no heap, the scratch activations on the stack and bounded by
 * the generated sizes, the output clamped to the gain range the header states. The Makefile
 * already puts firmware/generated/ on the include path and compiles every core/*.c. */
#ifndef WMR_NN_GAINS_H
#define WMR_NN_GAINS_H

#endif
