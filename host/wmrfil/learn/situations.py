"""Random short-horizon situations for the gain search and rollout training.

A situation: a path (one of the paper's four or a random circle, lemniscate or line), a time on
it, an initial offset of the robot from the reference (position, heading, speed), a true robot
(the robot file's, with a payload and a +-10 % spread of alpha) and a disturbance draw (the paper's
kinematic and dynamic uncertainty at a random amplitude, or none).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from ..protocol.messages import CONTROL_PERIOD_S
from ..model import wrap_angle
from ..robots import DEFAULT_ROBOT, load_robot
from ..trajectories import Circle, Lemniscate, Line, Step, Trajectory
from .torch_plant import Situations


@dataclass(frozen=True)
class SituationSpec:
    horizon_s: float = 3.0
    ts: float = CONTROL_PERIOD_S  # the firmware's control period (protocol/wmr.toml)
    offset_sigma_m: float = 0.3
    heading_sigma_rad: float = 0.5
    payload_max_kg: float = 0.6
    alpha_spread: float = 0.1
    kinematic_amp_max: float = 1.5
    dynamic_amp_max: float = 1.0
    disturbed_fraction: float = 0.5
    robot: str = DEFAULT_ROBOT  # robot file (name or path) the situations' true robots spread around

    def __post_init__(self) -> None:
        if not self.horizon_s >= self.ts > 0:
            raise ValueError("the horizon must be at least one control period")


def _random_path(rng: np.random.Generator) -> Trajectory:
    kind = rng.integers(0, 7)
    if kind == 0:
        return Circle()
    if kind == 1:
        return Lemniscate()
    if kind == 2:
        return Line()
    if kind == 3:
        return Step()
    if kind == 4:
        return Circle(radius=float(rng.uniform(0.5, 2.0)), rate=float(rng.choice([-1, 1]) * rng.uniform(0.3, 1.0)))
    if kind == 5:
        return Lemniscate(scale=float(rng.uniform(0.5, 1.5)))
    return Line(slope=float(np.tan(rng.uniform(-1.3, 1.3))))


def sample_situations(n: int, rng: np.random.Generator, spec: SituationSpec | None = None) -> Situations:
    spec = spec or SituationSpec()
    steps = int(round(spec.horizon_s / spec.ts))
    ref = np.empty((n, steps + 1, 5))
    state0 = np.zeros((n, 5))
    alpha = np.empty((n, 6))
    t0 = np.empty(n)
    kin, dyn = np.zeros(n), np.zeros(n)
    base = load_robot(spec.robot)
    for i in range(n):
        path = _random_path(rng)
        start = float(rng.uniform(0.0, max(path.default_duration - spec.horizon_s, 0.0)))
        r = path.sample(start + np.arange(steps + 1) * spec.ts)
        ref[i] = np.stack([r.x_ref, r.y_ref, r.x_ref_dot, r.y_ref_dot, r.psi_ref], axis=-1)
        state0[i, 0] = r.x_ref[0] + rng.normal(0, spec.offset_sigma_m)
        state0[i, 1] = r.y_ref[0] + rng.normal(0, spec.offset_sigma_m)
        state0[i, 2] = wrap_angle(r.psi_ref[0] + rng.normal(0, spec.heading_sigma_rad))
        state0[i, 3] = r.speed[0] * rng.uniform(0.0, 1.0)
        payload = float(rng.uniform(0.0, spec.payload_max_kg))
        robot = base.params(payload if base.physical is not None else 0.0)
        alpha[i] = np.asarray(robot.alpha) * rng.uniform(1 - spec.alpha_spread, 1 + spec.alpha_spread, 6)
        t0[i] = start
        if rng.uniform() < spec.disturbed_fraction:
            kin[i] = rng.uniform(0.0, spec.kinematic_amp_max)
            dyn[i] = rng.uniform(0.0, spec.dynamic_amp_max)
    as_t = lambda a: torch.as_tensor(a, dtype=torch.float64)  # noqa: E731
    return Situations(as_t(ref), as_t(state0), as_t(alpha), as_t(t0), as_t(kin), as_t(dyn))
