"""The proposed controller (paper section III, figure 2): NN gains -> eq. 41 -> + MRAC term.

Per control period, for each robot (docs/controller.md):
    (kx, ky) = MLP(x_ref, y_ref, psi_ref, x_h, y_h, psi)            gain network (learn/gain_model.py)
    (u_k, w_k) = eq. 41 with those gains, lx = ly = 0.1 m/s          kinematic law (control_law.py)
    u_a = beta1 (h - h_ref) + beta2 h_ref'                               MRAC term, world velocity of h
    (u, w) = (u_k, w_k) + J(psi)^-1 u_a                              the command
    MRAC update with hedge = J(psi) (limit(u, w) - (u, w))           mrac.py, MracState.step
`use_mrac=False` gives the NN-gain kinematic law alone (for the ablation in docs/controller.md).

`ProposedOptions` holds the deviations from the paper (docs/controller.md, "The improved
controller"); `ProposedOptions.paper()` switches every one off (`--controller proposed-paper`).
"""
from __future__ import annotations

from dataclasses import dataclass
from enum import Enum
from pathlib import Path
from typing import Protocol

import numpy as np

from ..control_law import SATURATION, kinematic_law, law_correction, limit_command, point_velocity_to_command
from ..learn.weights import GainMlpWeights, network_inputs
from ..learn.onnx_io import read_onnx
from ..model import Limits
from ..resources import model_path
from ..trajectories import Reference
from .base import Command, Observation
from .mrac import MracDesign, MracGains, MracState, point_jacobian


class Saturation(str, Enum):
    PAPER = "paper"  # lx = ly = 0.1 m/s (table 2)
    LIMITS = "limits"  # lx = ly = scale * min(u_max, a w_max): what h can do in any direction


def saturation_from_limits(a: float, limits: Limits, scale: float = 1.0) -> float:
    """The radius of the velocity disc the point h reaches in every direction from the command box
    |u| <= u_max, |w| <= w_max: along the body axis u_max, across it a w_max (J(psi) = R(psi) diag(1, a))."""
    return scale * min(limits.u_max, a * limits.w_max)


@dataclass(frozen=True)
class ProposedOptions:
    """Named deviations from the paper's controller (docs/controller.md); `paper()` has none.

    saturation, saturation_scale: eq. 41's lx = ly, the paper's 0.1 m/s or from the robot's limits.
    law_hedge: also hedge the reference model by the law's own tanh cut (c(h) - K_m (h_ref - h)), so
        e = h - h_m measures only what the robot fails to do of what the law asked: with a right
        model and no disturbance it stays near 0 and the MRAC has nothing to learn.
    dead_zone_m: no adaptation gradient while |e| is below it [m] (sigma leakage still runs).
    exact_feedforward: the reference model's feed-forward is the path's displacement over the
        coming period, not Ts times the reference velocity at the tick (MracState.step): the Euler
        step leaves h_m Ts a_c / (2 K_lqr) off a curved path (25 mm on the circle) and the MRAC
        teaches the robot to follow it there (docs/model.md, "Tracking accuracy").
    """

    saturation: Saturation = Saturation.LIMITS
    saturation_scale: float = 3.0  # chosen on the baselines' tuning objective (docs/controller.md)
    law_hedge: bool = True
    dead_zone_m: float = 0.02
    exact_feedforward: bool = True

    def __post_init__(self) -> None:
        object.__setattr__(self, "saturation", Saturation(self.saturation))
        if not self.saturation_scale > 0 or self.dead_zone_m < 0:
            raise ValueError("saturation_scale must be > 0 and dead_zone_m >= 0")

    @staticmethod
    def paper() -> "ProposedOptions":
        return ProposedOptions(saturation=Saturation.PAPER, law_hedge=False, dead_zone_m=0.0, exact_feedforward=False)


class FixedGains:
    """A gain model that always answers (kx, ky): the firmware's nn_enable = 0."""

    def __init__(self, kx: float, ky: float) -> None:
        self.kx, self.ky = kx, ky

    def forward(self, x: np.ndarray) -> np.ndarray:
        return np.tile([self.kx, self.ky], (len(x), 1))


class GainModel(Protocol):
    """`forward((n, 6)) -> (n, 2)` gains. A model may also stack its own inputs with
    `network_inputs(x_ref, y_ref, psi_ref, x_h, y_h, psi)`: the firmware's kernel twin does, in the
    C's float32 (learn/gain_kernel.py); the others get learn/weights.network_inputs, float64."""

    def forward(self, x: np.ndarray) -> np.ndarray: ...


def robot_model_path(robot_name: str) -> Path:
    """The network trained for one robot (`host-tool train --robot R --saturation limits --out models/R`);
    a robot without one (a custom robot) gets the committed table2 network, models/gain_mlp.onnx."""
    default = model_path()
    path = robot_model_dir(robot_name) / default.name
    return path if path.exists() else default


def robot_model_dir(robot_name: str) -> Path:
    """models/<robot>/: that robot's trained network and its baselines' tuning (baselines.json)."""
    return model_path().parent / robot_name


def load_gain_model(path: str | Path | None = None) -> GainMlpWeights:
    """The committed model (models/gain_mlp.onnx) or another file; ModelFileError names any problem."""
    return read_onnx(path or model_path())


class ProposedController:
    name = "proposed"

    def __init__(self, a: float, limits: Limits, gain_model: GainModel | None = None,
                 mrac: MracGains | None = None, use_mrac: bool = True, lx: float | None = None,
                 ly: float | None = None, options: ProposedOptions | None = None) -> None:
        """options default to the paper's (the firmware's); lx, ly given explicitly override them."""
        self.options = options or ProposedOptions.paper()
        l_default = SATURATION if self.options.saturation is Saturation.PAPER \
            else saturation_from_limits(a, limits, self.options.saturation_scale)
        self.a, self.limits = a, limits
        self.lx = l_default if lx is None else lx
        self.ly = l_default if ly is None else ly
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
        stack = getattr(self.gain_model, "network_inputs", network_inputs)
        x = stack(ref.x_ref, ref.y_ref, ref.psi_ref, obs.x_h, obs.y_h, obs.psi)
        return self.gain_model.forward(np.broadcast_to(x, (obs.x_h.shape[0], 6)))

    def step(self, t: float, obs: Observation, ref: Reference, dt: float) -> Command:
        n = obs.x_h.shape[0]
        k = self.gains(obs, ref)
        u, w = kinematic_law(ref.x_ref - obs.x_h, ref.y_ref - obs.y_h, obs.psi, ref.x_ref_dot, ref.y_ref_dot,
                             k[:, 0], k[:, 1], self.lx, self.ly, self.a)
        diagnostics = {"kx": k[:, 0].copy(), "ky": k[:, 1].copy()}
        if self.use_mrac:
            h = np.stack([obs.x_h, obs.y_h], axis=-1)
            h_ref = np.broadcast_to(np.stack([ref.x_ref, ref.y_ref], axis=-1), (n, 2))
            r = np.broadcast_to(np.stack([ref.x_ref_dot, ref.y_ref_dot], axis=-1), (n, 2))
            u_a = self.mrac.adaptive_term(h - h_ref, r)
            du, dw = point_velocity_to_command(u_a[:, 0], u_a[:, 1], obs.psi, self.a)
            u, w = u + du, w + dw
            u_lim, w_lim = limit_command(u, w, self._prev[:, 0], self._prev[:, 1], self.limits, dt)
            shortfall = np.stack([u_lim - u, w_lim - w], axis=-1)
            hedge = np.einsum("nij,nj->ni", point_jacobian(obs.psi, self.a), shortfall)
            if self.options.law_hedge:
                cut = np.stack(law_correction(h_ref[:, 0] - h[:, 0], h_ref[:, 1] - h[:, 1], k[:, 0], k[:, 1], self.lx,
                                              self.ly), axis=-1)
                hedge = hedge + cut - (h_ref - h) @ self.design.k_lqr.T
            e = self.mrac.step(h, h_ref, r, hedge, self.design, dt, dead_zone=self.options.dead_zone_m,
                               exact_feedforward=self.options.exact_feedforward)
            self._prev = np.stack([u_lim, w_lim], axis=-1)
            diagnostics.update({"mrac_error": np.linalg.norm(e, axis=-1),
                                "beta_norm": np.sqrt((self.mrac.beta1 ** 2).sum((1, 2))
                                                     + (self.mrac.beta2 ** 2).sum((1, 2)))})
        return Command(np.broadcast_to(u, (n,)).copy(), np.broadcast_to(w, (n,)).copy(), diagnostics)
