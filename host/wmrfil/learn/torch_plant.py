"""A differentiable torch twin of the closed loop: eq. 12 plant (RK4), eq. 41 law, speed limiter.

Used twice: by the gain search (the gradient of the short-horizon cost with respect to constant
gains, for scipy) and by rollout training (the same cost backpropagated into the MLP). It mirrors
wmrfil.model.dynamic_derivative, wmrfil.disturbances.Disturbance.delta (kinematic and dynamic
parts) and wmrfil.control_law; tests/controller checks it against the numpy simulator.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import torch

from ..control_law import SATURATION
from ..protocol.messages import CONTROL_PERIOD_S
from ..model import RobotParams

GainFn = Callable[[torch.Tensor, torch.Tensor], torch.Tensor]  # (ref pose (B,3), pose (B,3)) -> (B,2)


@dataclass(frozen=True)
class LoopConstants:
    """One robot's a and speed limits, eq. 41's lx, ly (`for_robot`), and the loop's timing and cost."""

    a: float
    lx: float
    ly: float
    u_max: float
    w_max: float
    ts: float = CONTROL_PERIOD_S  # the firmware's control period (protocol/wmr.toml)
    substeps: int = 5
    smoothness_weight: float = 0.05  # rho: penalty on the change of (u, a w) between periods

    @staticmethod
    def for_robot(robot: RobotParams, saturation: float = SATURATION) -> "LoopConstants":
        """The loop of one robot: its a and speed limits, eq. 41's lx = ly = saturation (the paper's
        by default)."""
        return LoopConstants(a=robot.a, lx=saturation, ly=saturation, u_max=robot.limits.u_max,
                             w_max=robot.limits.w_max)


@dataclass
class Situations:
    """A batch of B short runs; tensors are float64.

    ref: (B, K+1, 5) reference at the control instants: x, y, x_dot, y_dot, psi_ref.
    state0: (B, 5) initial [x_h, y_h, psi, u, w]; alpha: (B, 6) true eq. 12 parameters;
    t0: (B,) absolute start time (the paper's disturbances depend on t); kin_amp, dyn_amp: (B,).
    """

    ref: torch.Tensor
    state0: torch.Tensor
    alpha: torch.Tensor
    t0: torch.Tensor
    kin_amp: torch.Tensor
    dyn_amp: torch.Tensor

    def __len__(self) -> int:
        return int(self.ref.shape[0])

    def subset(self, index: torch.Tensor) -> "Situations":
        return Situations(self.ref[index], self.state0[index], self.alpha[index], self.t0[index],
                          self.kin_amp[index], self.dyn_amp[index])

    def repeat(self, times: int) -> "Situations":
        return Situations(self.ref.repeat(times, 1, 1), self.state0.repeat(times, 1), self.alpha.repeat(times, 1),
                          self.t0.repeat(times), self.kin_amp.repeat(times), self.dyn_amp.repeat(times))


def _derivative(state: torch.Tensor, cmd: torch.Tensor, alpha: torch.Tensor, a: float, t: torch.Tensor,
                kin_amp: torch.Tensor, dyn_amp: torch.Tensor) -> torch.Tensor:
    psi, u, w = state[:, 2], state[:, 3], state[:, 4]
    c, s = torch.cos(psi), torch.sin(psi)
    a1, a2, a3, a4, a5, a6 = alpha.unbind(-1)
    lateral = kin_amp * torch.sin(t)
    return torch.stack([
        u * c - a * w * s - lateral * s,
        u * s + a * w * c + lateral * c,
        w,
        (a3 / a1) * w * w - (a4 / a1) * u + cmd[:, 0] / a1 + dyn_amp * (2 * torch.sin(t) + torch.cos(t)),
        -(a5 / a2) * u * w - (a6 / a2) * w + cmd[:, 1] / a2 + dyn_amp * (2 * torch.cos(t) - torch.sin(t)),
    ], dim=-1)


def kinematic_law(x_e: torch.Tensor, y_e: torch.Tensor, psi: torch.Tensor, x_ref_dot: torch.Tensor,
                  y_ref_dot: torch.Tensor, gains: torch.Tensor, k: LoopConstants) -> tuple[torch.Tensor, torch.Tensor]:
    """Eq. 41 (docs/conventions.md), gains (B, 2) = (kx, ky)."""
    px = x_ref_dot + k.lx * torch.tanh(gains[:, 0] / k.lx * x_e)
    py = y_ref_dot + k.ly * torch.tanh(gains[:, 1] / k.ly * y_e)
    c, s = torch.cos(psi), torch.sin(psi)
    return c * px + s * py, (-s * px + c * py) / k.a


def rollout(sit: Situations, gain_fn: GainFn, k: LoopConstants) -> torch.Tensor:
    """Cost per situation (B,): sum over periods of Ts (|h_ref - h|^2 after the period + rho |d(u, a w)|^2)."""
    state = sit.state0
    steps = sit.ref.shape[1] - 1
    h = k.ts / k.substeps
    cost = torch.zeros(len(sit), dtype=state.dtype)
    prev = torch.stack([state[:, 3], k.a * state[:, 4]], dim=-1)
    for i in range(steps):
        ref = sit.ref[:, i]
        ref_pose = torch.stack([ref[:, 0], ref[:, 1], ref[:, 4]], dim=-1)
        gains = gain_fn(ref_pose, state[:, :3])
        u, w = kinematic_law(ref[:, 0] - state[:, 0], ref[:, 1] - state[:, 1], state[:, 2], ref[:, 2], ref[:, 3],
                             gains, k)
        cmd = torch.stack([u.clamp(-k.u_max, k.u_max), w.clamp(-k.w_max, k.w_max)], dim=-1)
        t_start = sit.t0 + i * k.ts
        for j in range(k.substeps):
            t = t_start + j * h
            k1 = _derivative(state, cmd, sit.alpha, k.a, t, sit.kin_amp, sit.dyn_amp)
            k2 = _derivative(state + h / 2 * k1, cmd, sit.alpha, k.a, t + h / 2, sit.kin_amp, sit.dyn_amp)
            k3 = _derivative(state + h / 2 * k2, cmd, sit.alpha, k.a, t + h / 2, sit.kin_amp, sit.dyn_amp)
            k4 = _derivative(state + h * k3, cmd, sit.alpha, k.a, t + h, sit.kin_amp, sit.dyn_amp)
            state = state + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        nxt = sit.ref[:, i + 1]
        err2 = (nxt[:, 0] - state[:, 0]) ** 2 + (nxt[:, 1] - state[:, 1]) ** 2
        scaled = torch.stack([cmd[:, 0], k.a * cmd[:, 1]], dim=-1)
        cost = cost + k.ts * (err2 + k.smoothness_weight * ((scaled - prev) ** 2).sum(-1))
        prev = scaled
    return cost
