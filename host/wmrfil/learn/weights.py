"""The gain MLP (paper table 1: 6-50-50-2, sigmoid hidden units) and its numpy twin.

Inputs: (x_ref, y_ref, psi_ref, x_h, y_h, psi): the reference pose (point on the path, tangent heading)
and the current pose of the point h, in metres and radians (headings wrapped to (-pi, pi]).
The model is, exactly (the C export must reproduce every step):

    x_n = (x - input_mean) / input_std                       (6)
    h1  = sigmoid(W1 x_n + b1)                               (50)
    h2  = sigmoid(W2 h1 + b2)                                (50)
    k   = gain_min + (gain_max - gain_min) * sigmoid(W3 h2 + b3)   (2) = (kx, ky) [1/s]

so the normalisation and the gain range are part of the model, and the gains can never leave
[gain_min, gain_max].
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

N_INPUTS, N_HIDDEN, N_OUTPUTS = 6, 50, 2
INPUT_NAMES = ("x_ref", "y_ref", "psi_ref", "x_h", "y_h", "psi")


@dataclass(frozen=True)
class GainRange:
    """Bounds of (kx, ky) [1/s]; the output sigmoid maps onto them."""

    low: tuple[float, float] = (0.05, 0.05)
    high: tuple[float, float] = (5.0, 5.0)

    def __post_init__(self) -> None:
        if len(self.low) != 2 or len(self.high) != 2 or not all(0 <= lo < hi for lo, hi in zip(self.low, self.high)):
            raise ValueError(f"gain range needs 0 <= low < high for kx and ky, got {self.low}, {self.high}")


@dataclass(frozen=True)
class GainMlpWeights:
    """Every number of the model, as float32 numpy arrays in the layout of the formula above."""

    input_mean: np.ndarray  # (6,)
    input_std: np.ndarray  # (6,)
    w1: np.ndarray  # (50, 6)
    b1: np.ndarray  # (50,)
    w2: np.ndarray  # (50, 50)
    b2: np.ndarray  # (50,)
    w3: np.ndarray  # (2, 50)
    b3: np.ndarray  # (2,)
    gain_min: np.ndarray  # (2,)
    gain_max: np.ndarray  # (2,)

    SHAPES = {"input_mean": (N_INPUTS,), "input_std": (N_INPUTS,), "w1": (N_HIDDEN, N_INPUTS), "b1": (N_HIDDEN,),
              "w2": (N_HIDDEN, N_HIDDEN), "b2": (N_HIDDEN,), "w3": (N_OUTPUTS, N_HIDDEN), "b3": (N_OUTPUTS,),
              "gain_min": (N_OUTPUTS,), "gain_max": (N_OUTPUTS,)}

    def __post_init__(self) -> None:
        for name, shape in self.SHAPES.items():
            value = getattr(self, name)
            if value.shape != shape:
                raise ValueError(f"gain model: {name} has shape {value.shape}, expected {shape} (a 6-50-50-2 MLP)")
            if not np.all(np.isfinite(value)):
                raise ValueError(f"gain model: {name} has non-finite values")
        if np.any(self.input_std <= 0):
            raise ValueError("gain model: input_std must be > 0")
        if np.any(self.gain_max <= self.gain_min):
            raise ValueError("gain model: gain_max must exceed gain_min")

    def forward(self, x: np.ndarray) -> np.ndarray:
        """(n, 6) -> (n, 2) gains, in float64 (the float32 weights promoted)."""
        x = np.asarray(x, dtype=np.float64)
        if x.ndim != 2 or x.shape[1] != N_INPUTS:
            raise ValueError(f"gain model input must be (n, 6), got {x.shape}")
        xn = (x - self.input_mean) / self.input_std
        h1 = _sigmoid(xn @ self.w1.T.astype(np.float64) + self.b1)
        h2 = _sigmoid(h1 @ self.w2.T.astype(np.float64) + self.b2)
        return self.gain_min + (self.gain_max - self.gain_min) * _sigmoid(h2 @ self.w3.T.astype(np.float64) + self.b3)


def _sigmoid(x: np.ndarray) -> np.ndarray:
    return 0.5 * (1.0 + np.tanh(0.5 * x))  # overflow-free form of 1 / (1 + exp(-x))


def network_inputs(x_ref: np.ndarray, y_ref: np.ndarray, psi_ref: np.ndarray, x_h: np.ndarray, y_h: np.ndarray,
                   psi: np.ndarray) -> np.ndarray:
    """Stack the six inputs (n, 6), headings wrapped to (-pi, pi]."""
    def wrap(a: np.ndarray) -> np.ndarray:
        return np.pi - np.mod(np.pi - np.asarray(a, dtype=float), 2 * np.pi)
    return np.stack(np.broadcast_arrays(x_ref, y_ref, wrap(psi_ref), x_h, y_h, wrap(psi)), axis=-1).astype(float)
