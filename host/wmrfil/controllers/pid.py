"""PID baseline (paper section IV.B: kp 10.76, kd 8.54, ki -0.253).

Reading (docs/baselines.md): one PID per world axis on the position error e of the point h; its
output is the velocity of h, turned into (u, w) by the inverse of eq. 41's matrix. With
h' = v, the derivative term kd e' = kd (h_ref' - v) makes an algebraic loop; solved as the
continuous-time (Simulink) model solves it:
    v = (kd h_ref' + kp e + ki int e) / (1 + kd)
so the derivative acts as a feed-forward of kd/(1+kd) of the reference velocity and the
loop needs no differentiated (noisy) measurement. Ziegler-Nichols never yields a negative
integral gain; with ki < 0 the loop (1+kd) s^2 + kp s + ki has a real pole at about
+|ki|/kp = 0.024 1/s, so by default ki is taken with the stabilising sign (+0.253);
`PidGains(ki=-0.253)` reproduces the literal value. The integrator stops while the command
saturates (anti-windup).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..control_law import point_velocity_to_command
from ..model import Limits
from ..trajectories import Reference
from .base import Command, Observation


@dataclass(frozen=True)
class PidGains:
    kp: float = 10.76
    ki: float = 0.253
    kd: float = 8.54

    def __post_init__(self) -> None:
        if self.kp <= 0 or self.kd <= -1:
            raise ValueError(f"PID needs kp > 0 and kd > -1, got kp={self.kp}, kd={self.kd}")


class PidController:
    name = "pid"

    def __init__(self, a: float, limits: Limits, gains: PidGains | None = None) -> None:
        self.a, self.limits = a, limits
        self.gains = gains or PidGains()
        self._integral = np.zeros((1, 2))

    def reset(self, n: int) -> None:
        self._integral = np.zeros((n, 2))

    def step(self, t: float, obs: Observation, ref: Reference, dt: float) -> Command:
        g = self.gains
        e = np.stack([ref.x_ref - obs.x_h, ref.y_ref - obs.y_h], axis=-1)
        ff = np.stack(np.broadcast_arrays(ref.x_ref_dot, ref.y_ref_dot), axis=-1) * np.ones_like(e)
        trial_integral = self._integral + e * dt
        v = (g.kd * ff + g.kp * e + g.ki * trial_integral) / (1 + g.kd)
        u, w = point_velocity_to_command(v[:, 0], v[:, 1], obs.psi, self.a)
        saturated = (np.abs(u) > self.limits.u_max) | (np.abs(w) > self.limits.w_max)
        self._integral = np.where(saturated[:, None], self._integral, trial_integral)
        return Command(u, w)
