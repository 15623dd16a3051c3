"""The adaptive dynamic controller of Martins et al. (the paper's baseline [27]).

The kinematic law (eq. 41) gives the desired velocities v_d = (u_d, w_d); the dynamic
compensation inverts the identified model (eq. 12 rows u', w') with estimates theta_hat:
    v_ref = G theta_hat,  G = [[s1, 0, -w^2, u, 0, 0], [0, s2, 0, 0, u w, w]]
    s1 = u_d' + l_u tanh(k_u / l_u (u_d - u)),   s2 = w_d' + l_w tanh(k_w / l_w (w_d - w))
    theta_hat' = gamma_scale * gamma * (G^T (v_d - v)) - sigma * theta_hat   (sigma-modification)
u_d', w_d' are backward differences of the kinematic commands. k_u, k_w, gamma, sigma are
Martins' published values (references.md) and the tanh saturation of s1, s2 his later form;
theta_hat starts at the nominal model the controller is given and is projected onto
[theta_min_ratio, theta_max_ratio] times it for the inertia and damping terms (1, 2, 4, 6), which
must stay positive for the inverse model to make sense. gamma_scale is the one number searched for this robot
(tools/tune_baselines.py, docs/baselines.md); the kinematic gains are the kinematic baseline's.
Martins' gamma was set for a Pioneer starting on its path; without the guards below, at this
robot's 1 m/s start from rest it drives theta_1 up to where the inner loop, sampled at 0.1 s,
goes unstable. Two standard guards (references.md, MRAC
robustness): the desired velocities are clipped to the robot's limits, and adaptation pauses
while the command it produces saturates.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..control_law import kinematic_law
from ..model import Limits
from ..trajectories import Reference
from .base import Command, Observation
from .kinematic import KinematicGains


@dataclass(frozen=True)
class AdaptiveDynamicGains:
    k_u: float = 4.0
    k_w: float = 4.0
    gamma: tuple[float, ...] = (1.7, 1.1, 0.5, 0.3, 0.01, 0.5)
    sigma: tuple[float, ...] = (0.0005, 0.001, 0.001, 0.00006, 0.001, 0.001)
    gamma_scale: float = 0.07  # tools/tune_baselines.py on the default robot (docs/baselines.md)
    l_u: float = 1.0
    l_w: float = 1.0
    theta_min_ratio: float = 0.2
    theta_max_ratio: float = 5.0

    def __post_init__(self) -> None:
        if len(self.gamma) != 6 or len(self.sigma) != 6:
            raise ValueError("gamma and sigma need 6 values each")
        if min(self.gamma) < 0 or min(self.sigma) < 0 or min(self.k_u, self.k_w, self.l_u, self.l_w) <= 0 \
                or self.gamma_scale < 0 or not 0 < self.theta_min_ratio <= 1 <= self.theta_max_ratio:
            raise ValueError("adaptive dynamic gains must be positive")


class AdaptiveDynamicController:
    name = "adaptive"

    def __init__(self, a: float, nominal_alpha: tuple[float, ...], limits: Limits,
                 kinematic: KinematicGains | None = None, gains: AdaptiveDynamicGains | None = None) -> None:
        self.a, self.limits = a, limits
        self.kinematic = kinematic or KinematicGains()
        self.gains = gains or AdaptiveDynamicGains()
        self.theta0 = np.asarray(nominal_alpha, dtype=float)
        self.reset(1)

    def reset(self, n: int) -> None:
        g, positive = self.gains, np.array([1, 1, 0, 1, 0, 1], dtype=bool)
        span = np.abs(self.theta0)
        self._theta_low = np.where(positive, g.theta_min_ratio * span, -np.inf)
        self._theta_high = np.where(positive, g.theta_max_ratio * span, np.inf)
        self.theta = np.tile(self.theta0, (n, 1))
        self._prev_vd: np.ndarray | None = None

    def step(self, t: float, obs: Observation, ref: Reference, dt: float) -> Command:
        k, g = self.kinematic, self.gains
        u_d, w_d = kinematic_law(ref.x_ref - obs.x_h, ref.y_ref - obs.y_h, obs.psi, ref.x_ref_dot, ref.y_ref_dot,
                                 k.kx, k.ky, k.lx, k.ly, self.a)
        # Ask only for velocities the robot can reach: the inverse model would otherwise chase an
        # unreachable w_d (the lemniscate's tips ask for 5.7 rad/s) and adapt on the shortfall.
        vd = np.stack([np.clip(u_d, -self.limits.u_max, self.limits.u_max),
                       np.clip(w_d, -self.limits.w_max, self.limits.w_max)], axis=-1)
        vd_dot = np.zeros_like(vd) if self._prev_vd is None else (vd - self._prev_vd) / dt
        self._prev_vd = vd
        u, w = obs.u, obs.w
        err = vd - np.stack([u, w], axis=-1)
        s1 = vd_dot[:, 0] + g.l_u * np.tanh(g.k_u / g.l_u * err[:, 0])
        s2 = vd_dot[:, 1] + g.l_w * np.tanh(g.k_w / g.l_w * err[:, 1])
        zero = np.zeros_like(u)
        G = np.stack([np.stack([s1, zero, -w * w, u, zero, zero], axis=-1),
                      np.stack([zero, s2, zero, zero, u * w, w], axis=-1)], axis=1)  # (n, 2, 6)
        v_ref = np.einsum("nij,nj->ni", G, self.theta)
        saturated = (np.abs(v_ref[:, 0]) > self.limits.u_max) | (np.abs(v_ref[:, 1]) > self.limits.w_max)
        theta_dot = g.gamma_scale * np.asarray(g.gamma) * np.einsum("nij,ni->nj", G, err) \
            - np.asarray(g.sigma) * self.theta
        theta_dot = np.where(saturated[:, None], 0.0, theta_dot)  # no adaptation on a clipped command
        self.theta = np.clip(self.theta + dt * theta_dot, self._theta_low, self._theta_high)
        return Command(v_ref[:, 0], v_ref[:, 1],
                       {"kx": np.full(u.shape, k.kx), "ky": np.full(u.shape, k.ky),
                        "theta_norm": np.linalg.norm(self.theta - self.theta0, axis=-1)})
