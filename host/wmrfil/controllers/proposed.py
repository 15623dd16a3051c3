"""The proposed controller (paper section III, figure 2): NN gains -> eq. 41 -> + MRAC term.

Per control period, for each robot (docs/controller.md):
    (kx, ky) = MLP(x_r, y_r, psi_r, x_h, y_h, psi)                  gain network (learn/gain_model.py)
    (u_k, w_k) = eq. 41 with those gains, lx = ly = 0.1 m/s          kinematic law (control_law.py)
    u_a = beta1 (h - h_d) + beta2 h_d'                               MRAC term, world velocity of h
    (u, w) = (u_k, w_k) + J(psi)^-1 u_a                              the command
    MRAC update with hedge = J(psi) (limit(u, w) - (u, w))           mrac.py, MracState.step
`use_mrac=False` gives the NN-gain kinematic law alone (for the ablation in docs/controller.md).
"""
from __future__ import annotations

from pathlib import Path
from typing import Protocol

import numpy as np

from ..control_law import kinematic_law, limit_command, point_velocity_to_command
from ..learn.weights import GainMlpWeights, network_inputs
from ..learn.onnx_io import read_onnx
from ..model import Limits
from ..resources import model_path
from ..trajectories import Reference
from .base import Command, Observation
from .mrac import MracDesign, MracGains, MracState, point_jacobian

SATURATION = 0.1  # lx = ly [m/s], paper table 2


class FixedGains:
    """A gain model that always answers (kx, ky): the firmware's nn_enable = 0."""

    def __init__(self, kx: float, ky: float) -> None:
        self.kx, self.ky = kx, ky

    def forward(self, x: np.ndarray) -> np.ndarray:
        return np.tile([self.kx, self.ky], (len(x), 1))


class GainModel(Protocol):
    def forward(self, x: np.ndarray) -> np.ndarray: ...


def load_gain_model(path: str | Path | None = None) -> GainMlpWeights:
    """The committed model (models/gain_mlp.onnx) or another file; ModelFileError names any problem."""
    return read_onnx(path or model_path())


class ProposedController:
    name = "proposed"

    def __init__(self, a: float, limits: Limits, gain_model: GainModel | None = None,
                 mrac: MracGains | None = None, use_mrac: bool = True, lx: float = SATURATION,
                 ly: float = SATURATION) -> None:
        self.a, self.limits, self.lx, self.ly = a, limits, lx, ly
        self.gain_model = gain_model if gain_model is not None else load_gain_model()
        self.design = MracDesign.from_gains(mrac)
        self.use_mrac = use_mrac
        self.reset(1)

    def reset(self, n: int) -> None:
        self.mrac = MracState.zeros(n)
        self._prev = np.zeros((n, 2))

    def set_previous_command(self, u: float, w: float) -> None:
        """The limited command the wheels got last period, when a limiter outside this controller
        (the firmware's) made it: the hedge and the acceleration limit then start from it."""
        self._prev[:] = (u, w)

    def gains(self, obs: Observation, ref: Reference) -> np.ndarray:
        x = network_inputs(ref.x, ref.y, ref.psi, obs.x, obs.y, obs.psi)
        return self.gain_model.forward(np.broadcast_to(x, (obs.x.shape[0], 6)))

    def step(self, t: float, obs: Observation, ref: Reference, dt: float) -> Command:
        n = obs.x.shape[0]
        k = self.gains(obs, ref)
        u, w = kinematic_law(ref.x - obs.x, ref.y - obs.y, obs.psi, ref.x_dot, ref.y_dot, k[:, 0], k[:, 1],
                             self.lx, self.ly, self.a)
        diagnostics = {"kx": k[:, 0].copy(), "ky": k[:, 1].copy()}
        if self.use_mrac:
            h = np.stack([obs.x, obs.y], axis=-1)
            h_d = np.broadcast_to(np.stack([ref.x, ref.y], axis=-1), (n, 2))
            r = np.broadcast_to(np.stack([ref.x_dot, ref.y_dot], axis=-1), (n, 2))
            u_a = self.mrac.adaptive_term(h - h_d, r)
            du, dw = point_velocity_to_command(u_a[:, 0], u_a[:, 1], obs.psi, self.a)
            u, w = u + du, w + dw
            u_lim, w_lim = limit_command(u, w, self._prev[:, 0], self._prev[:, 1], self.limits, dt)
            shortfall = np.stack([u_lim - u, w_lim - w], axis=-1)
            hedge = np.einsum("nij,nj->ni", point_jacobian(obs.psi, self.a), shortfall)
            e = self.mrac.step(h, h_d, r, hedge, self.design, dt)
            self._prev = np.stack([u_lim, w_lim], axis=-1)
            diagnostics.update({"mrac_error": np.linalg.norm(e, axis=-1),
                                "beta_norm": np.sqrt((self.mrac.beta1 ** 2).sum((1, 2))
                                                     + (self.mrac.beta2 ** 2).sum((1, 2)))})
        return Command(np.broadcast_to(u, (n,)).copy(), np.broadcast_to(w, (n,)).copy(), diagnostics)
