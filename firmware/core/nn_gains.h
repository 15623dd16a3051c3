/* The gain MLP (paper table 1: 6-50-50-2, sigmoid hidden units), inference from the header
 * `host-tool export` writes (firmware/generated/gain_mlp.h; docs/export.md):
 *
 *   x_n = (x - input_mean) / input_std
 *   h1  = sigmoid(L1 x_n),  h2 = sigmoid(L2 h1)
 *   k   = gain_min + (gain_max - gain_min) * sigmoid(L3 h2)          k = (kx, ky), 1/s
 *
 * with L z = W z + b from quantised W, b (int8 or int16 weights, one float scale per output row,
 * int32 biases at that scale) or, built with -DWMR_GAIN_MLP_FLOAT, the float weights. The
 * normalisation, the sigmoids and the gain map are float in both, so the gains stay in the range.
 * Callers include this header only, never the generated one. Scratch activations live on the
 * stack (2 x 50 floats); no heap, no state. */
#ifndef WMR_NN_GAINS_H
#define WMR_NN_GAINS_H

#include <stdbool.h>

#define WMR_NN_GAINS_N_INPUTS 6  /* x_ref, y_ref, psi_ref, x_h, y_h, psi (m, rad) */
#define WMR_NN_GAINS_N_OUTPUTS 2 /* kx, ky (1/s) */

/* Gains for one input vector, in the order above (headings wrapped to (-pi, pi], as the model
 * was trained; wmr_wrap_angle). Returns false when an input or a result is not finite: the
 * gains are then gain_min (a caller should fall back to its fixed gains). */
bool wmr_nn_gains_infer(const float inputs[WMR_NN_GAINS_N_INPUTS],
                        float gains[WMR_NN_GAINS_N_OUTPUTS]);

/* The range [low, high] the gains always lie in (from the exported model). */
void wmr_nn_gains_range(float low[WMR_NN_GAINS_N_OUTPUTS], float high[WMR_NN_GAINS_N_OUTPUTS]);

/* Weight bits of the compiled-in model: 8 or 16, or 32 for the float build. */
int wmr_nn_gains_weight_bits(void);

#endif
