/* The quantised gain MLP (core/nn_gains.c) against a double-precision evaluation of the float
 * weights that the same generated header carries (WMR_GAIN_MLP_FLOAT). */
#include <math.h>

#include "check.h"
#include "nn_gains.h"

#define WMR_GAIN_MLP_FLOAT
#include "gain_mlp.h"

static double sigmoid_d(double x)
{
    return 0.5 * (1.0 + tanh(0.5 * x));
}

static void dense_d(const float *w, const float *b, const double *in, int n_in, double *out,
                    int n_out)
{
    for (int i = 0; i < n_out; i++) {
        double acc = (double)b[i];
        for (int j = 0; j < n_in; j++) {
            acc += (double)w[i * n_in + j] * in[j];
        }
        out[i] = sigmoid_d(acc);
    }
}

static void reference(const float in[6], double gains[2])
{
    double x[GAIN_MLP_N_INPUTS];
    double h1[GAIN_MLP_N_HIDDEN];
    double h2[GAIN_MLP_N_HIDDEN];
    double unit[GAIN_MLP_N_OUTPUTS];
    for (int j = 0; j < GAIN_MLP_N_INPUTS; j++) {
        x[j] = ((double)in[j] - (double)gain_mlp_input_mean[j]) / (double)gain_mlp_input_std[j];
    }
    dense_d(gain_mlp_w1_f, gain_mlp_b1_f, x, GAIN_MLP_N_INPUTS, h1, GAIN_MLP_N_HIDDEN);
    dense_d(gain_mlp_w2_f, gain_mlp_b2_f, h1, GAIN_MLP_N_HIDDEN, h2, GAIN_MLP_N_HIDDEN);
    dense_d(gain_mlp_w3_f, gain_mlp_b3_f, h2, GAIN_MLP_N_HIDDEN, unit, GAIN_MLP_N_OUTPUTS);
    for (int i = 0; i < GAIN_MLP_N_OUTPUTS; i++) {
        gains[i] = (double)gain_mlp_gain_min[i] +
                   ((double)gain_mlp_gain_max[i] - (double)gain_mlp_gain_min[i]) * unit[i];
    }
}

void test_nn_gains(void)
{
    float low[2];
    float high[2];
    wmr_nn_gains_range(low, high);
    CHECK(low[0] == gain_mlp_gain_min[0] && high[1] == gain_mlp_gain_max[1]);
    CHECK(low[0] < high[0] && low[1] < high[1]);
    const int bits = wmr_nn_gains_weight_bits();
    CHECK(bits == 8 || bits == 16 || bits == 32);

    /* the bounds of issue 14: 0.5 % of the range at 8 bits, 0.1 % at 16 (tests/export measures
     * the figures against torch; this holds the C side to them on its own) */
    const double bound = (bits == 8 ? 0.005 : 0.001) * (double)(high[0] - low[0]);
    double worst = 0.0;
    int in_range = 1;
    for (int i = 0; i < 500; i++) {
        const float x[6] = {(float)(-20.0 + 0.09 * i), (float)(8.0 * sin(0.37 * i)),
                            (float)(3.1 * sin(0.11 * i)), (float)(-19.7 + 0.09 * i),
                            (float)(8.0 * sin(0.37 * i) + 0.3 * cos(0.5 * i)),
                            (float)(3.1 * cos(0.13 * i))};
        float k[2];
        double want[2];
        CHECK(wmr_nn_gains_infer(x, k));
        reference(x, want);
        for (int j = 0; j < 2; j++) {
            worst = fmax(worst, fabs((double)k[j] - want[j]));
            in_range = in_range && k[j] >= low[j] && k[j] <= high[j];
        }
    }
    CHECK(worst < bound);
    CHECK(worst > 0.0 || bits == 32); /* quantisation does change the gains a little */
    CHECK(in_range);

    /* far outside the data the sigmoids saturate: still finite and in range */
    const float far[6] = {1e30f, -1e30f, 3.0f, -1e30f, 1e30f, -3.0f};
    float k[2];
    CHECK(wmr_nn_gains_infer(far, k));
    CHECK(k[0] >= low[0] && k[0] <= high[0] && k[1] >= low[1] && k[1] <= high[1]);

    /* issue 12 defect 7: finite inputs so large that the first layer's sums overflow to
     * inf - inf = NaN, which reached the exponent's clamp (streamed references x = 3e38,
     * y = +-3e38): no undefined float-to-int conversion (-fsanitize=float-cast-overflow), and
     * whatever comes out is a gain in range or the fixed-gain fallback */
    const float huge[6] = {3e38f, -3e38f, 3.0f, -3e38f, 3e38f, -3.0f};
    const bool huge_ok = wmr_nn_gains_infer(huge, k);
    CHECK(isfinite(k[0]) && isfinite(k[1]));
    CHECK(!huge_ok || (k[0] >= low[0] && k[0] <= high[0] && k[1] >= low[1] && k[1] <= high[1]));

    /* a non-finite input: false, and the gains are the bottom of the range, never NaN */
    const float bad[6] = {0.0f, NAN, 0.0f, 0.0f, 0.0f, 0.0f};
    CHECK(!wmr_nn_gains_infer(bad, k));
    CHECK(k[0] == low[0] && k[1] == low[1]);
    const float inf_in[6] = {0.0f, 0.0f, 0.0f, INFINITY, 0.0f, 0.0f};
    CHECK(!wmr_nn_gains_infer(inf_in, k));
    CHECK(k[0] == low[0] && k[1] == low[1]);
}
