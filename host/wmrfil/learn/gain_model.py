"""The gain MLP in torch (the model of weights.py's formula), for training."""
from __future__ import annotations

import numpy as np
import torch
from torch import nn

from .weights import INPUT_NAMES, N_HIDDEN, N_INPUTS, N_OUTPUTS, GainMlpWeights, GainRange, network_inputs

__all__ = ["INPUT_NAMES", "GainMLP", "GainMlpWeights", "GainRange", "network_inputs"]


class GainMLP(nn.Module):
    """The torch model; `weights()` gives the same numbers as a GainMlpWeights."""

    def __init__(self, input_mean: np.ndarray, input_std: np.ndarray, gain_range: GainRange) -> None:
        super().__init__()
        self.register_buffer("input_mean", torch.tensor(np.array(input_mean, dtype=np.float32)))
        self.register_buffer("input_std", torch.tensor(np.array(input_std, dtype=np.float32)))
        self.register_buffer("gain_min", torch.tensor(gain_range.low, dtype=torch.float32))
        self.register_buffer("gain_max", torch.tensor(gain_range.high, dtype=torch.float32))
        self.hidden1 = nn.Linear(N_INPUTS, N_HIDDEN)
        self.hidden2 = nn.Linear(N_HIDDEN, N_HIDDEN)
        self.output = nn.Linear(N_HIDDEN, N_OUTPUTS)

    def unit_gains(self, x: torch.Tensor) -> torch.Tensor:
        """The output sigmoid in [0, 1] (0 = gain_min, 1 = gain_max)."""
        xn = (x - self.input_mean) / self.input_std
        h = torch.sigmoid(self.hidden1(xn))
        h = torch.sigmoid(self.hidden2(h))
        return torch.sigmoid(self.output(h))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.gain_min + (self.gain_max - self.gain_min) * self.unit_gains(x)

    def weights(self) -> GainMlpWeights:
        def arr(t: torch.Tensor) -> np.ndarray:
            return t.detach().cpu().numpy().astype(np.float32).copy()
        return GainMlpWeights(arr(self.input_mean), arr(self.input_std), arr(self.hidden1.weight),
                              arr(self.hidden1.bias), arr(self.hidden2.weight), arr(self.hidden2.bias),
                              arr(self.output.weight), arr(self.output.bias), arr(self.gain_min), arr(self.gain_max))

    @staticmethod
    def from_weights(w: GainMlpWeights) -> "GainMLP":
        model = GainMLP(w.input_mean, w.input_std, GainRange(tuple(map(float, w.gain_min)),  # type: ignore[arg-type]
                                                              tuple(map(float, w.gain_max))))
        with torch.no_grad():
            for layer, weight, bias in ((model.hidden1, w.w1, w.b1), (model.hidden2, w.w2, w.b2),
                                        (model.output, w.w3, w.b3)):
                layer.weight.copy_(torch.tensor(np.array(weight)))
                layer.bias.copy_(torch.tensor(np.array(bias)))
        return model
