"""Seeded random smooth paths within a robot's limits, for sweeps.

x(t) and y(t) are each a sum of three sinusoids (random frequency, amplitude and phase) shifted to
start at the origin; time is then stretched so the path's turn rate stays within
speed_fraction * w_max, and space scaled so its peak speed is speed_fraction * u_max (checked on
a 2 ms grid over the duration). Derivatives are analytic, so the kinematic law's feed-forward is
exact. The same (seed, index) always gives the same path.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..model import Limits
from ..trajectories import Reference

COMPONENTS = 3
GRID_MARGIN = 1e-3  # a peak between 2 ms grid points exceeds the sampled one by far less


@dataclass(frozen=True)
class RandomPath:
    seed: int
    index: int
    duration: float = 30.0
    speed_fraction: float = 0.5
    limits: Limits = field(kw_only=True)  # the robot's (robot_by_name(NAME).limits): no default

    @property
    def name(self) -> str:
        return f"random-{self.seed}-{self.index}"

    @property
    def default_duration(self) -> float:
        return self.duration

    def __post_init__(self) -> None:
        rng = np.random.default_rng([self.seed, self.index, 7])
        omega = rng.uniform(0.2, 1.0, (2, COMPONENTS))
        amp = rng.uniform(0.3, 1.0, (2, COMPONENTS)) * rng.choice([-1.0, 1.0], (2, COMPONENTS))
        phase = rng.uniform(0.0, 2 * np.pi, (2, COMPONENTS))
        object.__setattr__(self, "_omega", omega)
        object.__setattr__(self, "_amp", amp)
        object.__setattr__(self, "_phase", phase)
        object.__setattr__(self, "_time_scale", 1.0)
        object.__setattr__(self, "_space_scale", 1.0)
        grid = np.arange(0.0, self.duration + 1e-9, 0.002)
        turn = float(np.abs(self.sample(grid).turn_rate).max()) * (1 + GRID_MARGIN)
        if turn > self.speed_fraction * self.limits.w_max:
            object.__setattr__(self, "_time_scale", self.speed_fraction * self.limits.w_max / turn)
        speed = float(self.sample(grid).speed.max())
        object.__setattr__(self, "_space_scale", self.speed_fraction * self.limits.u_max / speed)

    def sample(self, t: np.ndarray | float) -> Reference:
        t = np.asarray(t, dtype=float)
        ts, ss = self._time_scale, self._space_scale  # type: ignore[attr-defined]
        om, amp, ph = self._omega * ts, self._amp * ss, self._phase  # type: ignore[attr-defined]
        arg = om[:, :, None] * t.reshape(-1)[None, None, :] + ph[:, :, None]  # (2, K, T)
        pos = (amp[:, :, None] * (np.sin(arg) - np.sin(ph)[:, :, None])).sum(1)
        vel = (amp[:, :, None] * om[:, :, None] * np.cos(arg)).sum(1)
        acc = (-amp[:, :, None] * om[:, :, None] ** 2 * np.sin(arg)).sum(1)
        shape = t.shape
        return Reference(t, pos[0].reshape(shape), pos[1].reshape(shape), vel[0].reshape(shape),
                         vel[1].reshape(shape), acc[0].reshape(shape), acc[1].reshape(shape))
