#include "nn_gains.h"

#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "gain_mlp.h"

/* The dense layers are 97 % of the inference's multiply-adds: let GCC unroll their loops (the
 * loop overhead was as large as the arithmetic on the Cortex-M4; docs/bench.md). */
#if defined(__GNUC__) && !defined(__clang__)
#define WMR_UNROLLED __attribute__((optimize("unroll-loops")))
#else
#define WMR_UNROLLED
#endif

#if GAIN_MLP_N_INPUTS != WMR_NN_GAINS_N_INPUTS || GAIN_MLP_N_OUTPUTS != WMR_NN_GAINS_N_OUTPUTS
#error "generated/gain_mlp.h does not have the 6 inputs and 2 outputs nn_gains.h promises"
#endif

/* exp(x) for the sigmoid, without libm: x log2(e) = n + f with n integral and |f| <= 0.5;
 * 2^f by its degree-6 Taylor polynomial (relative error below 1.2e-7, float32 rounding's order);
 * 2^n written into the exponent bits. x is clamped to [-87, 87], where exp stays a normal float. */
static float exp_fast(float x)
{
    /* written so that NaN, for which every comparison is false, becomes -87: (int32_t)NaN below
     * would be undefined behaviour (reachable from the link with huge streamed references) */
    const float xc = (x > -87.0f) ? ((x < 87.0f) ? x : 87.0f) : -87.0f;
    const float y = 1.44269504f * xc;
    const int32_t n = (int32_t)(y + ((y >= 0.0f) ? 0.5f : -0.5f)); /* nearest, |y - n| <= 0.5 */
    const float f = (y - (float)n) * 0.693147181f;                 /* f ln 2, in [-0.347, 0.347] */
    const float p = 1.0f + f * (1.0f + f * (0.5f + f * (1.66666672e-1f + f * (4.16666679e-2f +
                                                   f * (8.33333377e-3f + f * 1.38888892e-3f)))));
    const uint32_t bits = (uint32_t)(n + 127) << 23;
    float scale;
    memcpy(&scale, &bits, sizeof scale);
    return p * scale;
}

/* 1 / (1 + exp(-x)): about 25 instructions where tanhf took several times that (docs/bench.md). */
static float sigmoid(float x)
{
    return 1.0f / (1.0f + exp_fast(-x));
}

#ifndef WMR_GAIN_MLP_FLOAT
/* out_i = sigmoid(scale_i * (bias_i + sum_j q_ij in_j)), the weights of row i contiguous. */
WMR_UNROLLED static void dense_sigmoid(const gain_mlp_weight_t *q, const float *scale, const int32_t *bias,
                          const float *in, size_t n_in, float *out, size_t n_out)
{
    for (size_t i = 0; i < n_out; i++) {
        float acc = (float)bias[i];
        const gain_mlp_weight_t *row = &q[i * n_in];
        for (size_t j = 0; j < n_in; j++) {
            acc += (float)row[j] * in[j];
        }
        out[i] = sigmoid(scale[i] * acc);
    }
}
#define LAYER(n) gain_mlp_w##n, gain_mlp_scale##n, gain_mlp_b##n
#else
/* out_i = sigmoid(b_i + sum_j w_ij in_j) */
WMR_UNROLLED static void dense_sigmoid(const float *w, const float *b, const float *in, size_t n_in,
                          float *out, size_t n_out)
{
    for (size_t i = 0; i < n_out; i++) {
        float acc = b[i];
        const float *row = &w[i * n_in];
        for (size_t j = 0; j < n_in; j++) {
            acc += row[j] * in[j];
        }
        out[i] = sigmoid(acc);
    }
}
#define LAYER(n) gain_mlp_w##n##_f, gain_mlp_b##n##_f
#endif

bool wmr_nn_gains_infer(const float inputs[WMR_NN_GAINS_N_INPUTS],
                        float gains[WMR_NN_GAINS_N_OUTPUTS])
{
    float x[GAIN_MLP_N_INPUTS];
    float h1[GAIN_MLP_N_HIDDEN];
    float h2[GAIN_MLP_N_HIDDEN];
    float unit[GAIN_MLP_N_OUTPUTS];
    bool finite = true;
    for (size_t j = 0; j < GAIN_MLP_N_INPUTS; j++) {
        finite = finite && isfinite(inputs[j]);
        x[j] = (inputs[j] - gain_mlp_input_mean[j]) / gain_mlp_input_std[j];
    }
    dense_sigmoid(LAYER(1), x, GAIN_MLP_N_INPUTS, h1, GAIN_MLP_N_HIDDEN);
    dense_sigmoid(LAYER(2), h1, GAIN_MLP_N_HIDDEN, h2, GAIN_MLP_N_HIDDEN);
    dense_sigmoid(LAYER(3), h2, GAIN_MLP_N_HIDDEN, unit, GAIN_MLP_N_OUTPUTS);
    for (size_t i = 0; i < GAIN_MLP_N_OUTPUTS; i++) {
        const float low = gain_mlp_gain_min[i];
        const float high = gain_mlp_gain_max[i];
        float k = low + (high - low) * unit[i];
        if (!isfinite(k)) {
            finite = false;
        }
        /* a NaN fails both tests and ends at low; rounding cannot leave the range either */
        gains[i] = (k > low) ? ((k < high) ? k : high) : low;
    }
    if (!finite) {
        for (size_t i = 0; i < GAIN_MLP_N_OUTPUTS; i++) {
            gains[i] = gain_mlp_gain_min[i];
        }
    }
    return finite;
}

void wmr_nn_gains_range(float low[WMR_NN_GAINS_N_OUTPUTS], float high[WMR_NN_GAINS_N_OUTPUTS])
{
    for (size_t i = 0; i < GAIN_MLP_N_OUTPUTS; i++) {
        low[i] = gain_mlp_gain_min[i];
        high[i] = gain_mlp_gain_max[i];
    }
}

int wmr_nn_gains_weight_bits(void)
{
#ifdef WMR_GAIN_MLP_FLOAT
    return 32;
#else
    return GAIN_MLP_WEIGHT_BITS;
#endif
}
