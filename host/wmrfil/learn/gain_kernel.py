"""The firmware's integer gain-MLP kernel (core/nn_gains.c) in numpy, operation for operation, and
the constants its header carries. docs/firmware.md derives the format and its error bounds.

Per layer l and output row i (weights q int16, accumulators int32, activations int16):

    layer 1:  x_q_j = sat32(trunc(x_n_j * 2^INPUT_FRAC_BITS))  (int32, saturated: VCVT.S32.F32 #26)
              acc_i = B_i + sum_j floor(x_q_j * q_ij / 2^16)                     (SMLAWB/SMLAWT)
    layer 2, 3: acc_i = B_i + sum_j q_ij a_j                                     (SMLAD, pairs)
    all:      t_i = floor(acc_i * M_i / 2^S_l)         z_i = t_i / 2^16  (the neuron's input)
              a_i = SIG[k] + floor((SIG[k+1] - SIG[k]) * f / 2^13),  u = clamp(t_i) + 2^20,
                    k = u >> 13, f = u & 8191     (a_i = (sigmoid(z_i) - 0.5) 2^16, linear
                    interpolation of the table SIG at z = -16 + k / 8)
    gains:    k_i = gain_min_i + (gain_max_i - gain_min_i) * (0.5 + a_i / 2^16)  (float32)

Only x_n = (x - mean) / std and the gain map are float (float32 in both, no contraction), so for
the same float32 inputs this twin and the C give the same integers and the same gains. The headings
are wrapped to (-pi, pi] in float32 as core/proposed_ctl.c does (wmr_wrap_angle), not in float64
and then rounded: the two differ by an ulp near +-pi, enough to move x_q and so one LSB of a gain.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

N_INPUTS = 6
INPUT_FRAC_BITS = 26          # x_q = x_n 2^26: |x_n| < 32 fits int32
INPUT_LIMIT = np.float32(2.0 ** (31 - INPUT_FRAC_BITS))  # 32: from |x_n| = 32 std x_q saturates (the sigmoids already do)
T_FRAC_BITS = 16              # t = z 2^16
SIG_Z_MAX = 16                # the table covers z in [-16, 16]
SIG_STEP_BITS = 3             # step 1/8 (issue 14: half the flash of 1/16; docs/firmware.md)
SIG_FRAC_BITS = T_FRAC_BITS - SIG_STEP_BITS  # 12
T_LIMIT = SIG_Z_MAX << T_FRAC_BITS           # |t| clamped to [-2^20, 2^20 - 1]
SIG_ENTRIES = 2 * SIG_Z_MAX * (1 << SIG_STEP_BITS) + 1  # 257
ACT_ONE = 1 << 16             # a = (sigmoid - 0.5) 2^16
ACC_LIMIT = 2 ** 31           # |acc| must stay below this for every input (export checks it)


def sigmoid_table() -> np.ndarray:
    """SIG[k] = round((sigmoid(-16 + k/8) - 0.5) 2^16), clipped to int16 (257 entries)."""
    z = -SIG_Z_MAX + np.arange(SIG_ENTRIES, dtype=np.float64) / (1 << SIG_STEP_BITS)
    v = np.rint(0.5 * np.tanh(0.5 * z) * ACT_ONE)
    return np.clip(v, -32767, 32767).astype(np.int64)


def sigmoid_q(t: np.ndarray, table: np.ndarray) -> np.ndarray:
    """The C's activation from t (int64 array): int16 values (sigmoid(t / 2^16) - 0.5) 2^16."""
    u = np.clip(t, -T_LIMIT, T_LIMIT - 1) + T_LIMIT
    k = u >> SIG_FRAC_BITS
    f = u & ((1 << SIG_FRAC_BITS) - 1)
    lo = table[k]
    return lo + (((table[k + 1] - lo) * f) >> SIG_FRAC_BITS)


PI_F = np.float32(np.pi)          # WMR_PI_F
TWO_PI_F = np.float32(2 * np.pi)  # WMR_TWO_PI_F


def wrap_angle_f32(a: np.ndarray) -> np.ndarray:
    """core/wmr_math.h's wmr_wrap_angle, float32 operation for operation: pi - ((pi - a) mod 2 pi),
    the remainder exact (np.fmod in float32 is, as wmr_fmod_two_pi)."""
    y = PI_F - np.asarray(a, dtype=np.float64).astype(np.float32)
    m = np.where((y >= -TWO_PI_F) & (y < TWO_PI_F), y, np.fmod(y, TWO_PI_F)).astype(np.float32)
    m = np.where(m < 0, m + TWO_PI_F, m).astype(np.float32)
    return PI_F - m


@dataclass(frozen=True)
class KernelLayer:
    q: np.ndarray        # (out, in) int64 weights, |q| <= 32767
    bias: np.ndarray     # (out,) int64: B_i, the accumulator's start
    mult: np.ndarray     # (out,) int64: M_i in [0, 2^31)
    shift: int           # S_l, one per layer


@dataclass(frozen=True)
class FirmwareGainKernel:
    """The gain network as the firmware computes it; `forward((n, 6)) -> (n, 2)` like GainMlpWeights."""

    input_mean: np.ndarray  # float32
    input_std: np.ndarray   # float32
    layers: tuple[KernelLayer, KernelLayer, KernelLayer]
    gain_min: np.ndarray    # float32
    gain_max: np.ndarray    # float32
    table: np.ndarray       # int64, sigmoid_table()

    @staticmethod
    def network_inputs(x_ref: np.ndarray, y_ref: np.ndarray, psi_ref: np.ndarray, x_h: np.ndarray,
                       y_h: np.ndarray, psi: np.ndarray) -> np.ndarray:
        """The six inputs (n, 6) as the C builds them: float32, headings by wrap_angle_f32."""
        def f32(v: np.ndarray) -> np.ndarray:
            return np.asarray(v, dtype=np.float64).astype(np.float32)
        columns = (f32(x_ref), f32(y_ref), wrap_angle_f32(psi_ref), f32(x_h), f32(y_h), wrap_angle_f32(psi))
        return np.stack(np.broadcast_arrays(*columns), axis=-1).astype(np.float64)

    def activations(self, x: np.ndarray) -> list[np.ndarray]:
        """The int16 activations of the three layers for float inputs (n, 6) (as float32, as the C gets them)."""
        x32 = np.asarray(x, dtype=np.float64).astype(np.float32).reshape(-1, N_INPUTS)
        xn = (x32 - self.input_mean) / self.input_std  # float32 ops, as the C
        xn = np.clip(np.nan_to_num(xn, nan=0.0), -INPUT_LIMIT, INPUT_LIMIT)
        a = np.clip(np.trunc(xn.astype(np.float64) * (1 << INPUT_FRAC_BITS)), -2.0 ** 31, 2.0 ** 31 - 1).astype(np.int64)
        out = []
        for n, layer in enumerate(self.layers):
            if n == 0:
                acc = layer.bias[None, :] + ((a[:, None, :] * layer.q[None, :, :]) >> 16).sum(axis=2)
            else:
                acc = layer.bias[None, :] + a @ layer.q.T
            t = (acc * layer.mult[None, :]) >> layer.shift
            a = sigmoid_q(t, self.table)
            out.append(a)
        return out

    def forward(self, x: np.ndarray) -> np.ndarray:
        a3 = self.activations(x)[-1]
        unit = np.float32(0.5) + a3.astype(np.float32) * np.float32(1.0 / ACT_ONE)
        k = self.gain_min + (self.gain_max - self.gain_min) * unit  # float32
        return np.clip(k, self.gain_min, self.gain_max).astype(np.float64)
