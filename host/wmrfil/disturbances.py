"""Disturbances of the paper (section IV): velocity uncertainty, wheel slip, payload, sensor noise.

A scenario is a `Disturbance`; `parse_disturbance("paper+slip")` builds one from preset names.
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .errors import InputError
from .model import PSI, U, W, RobotParams


@dataclass(frozen=True)
class Disturbance:
    """Amplitudes of each disturbance; all zero is the nominal plant.

    kinematic_amp: delta_x = -A sin t sin psi, delta_y = A sin t cos psi (paper: A = 1.5 m/s),
        a lateral velocity on the point h, i.e. eq. 14-15 with lateral slip speed v_s = A sin t.
    dynamic_amp: delta_v = A (2 sin t + cos t), delta_w = A (2 cos t - sin t) (paper: A = 1).
    slip_ratio: longitudinal slip of both wheels (0 = grip, 0.2 = sand): slip speed
        v_i^s = -slip_ratio * v_i opposes each wheel's ground speed (simplified eq. 16-17).
    lateral_slip_gain: lateral skid speed v_s = gain * u * w [s], the skid that grows with the
        centripetal acceleration (simplified eq. 14-15).
    payload_kg: mass added to the physical robot (eq. 13 recomputed); the controllers keep the
        nominal parameters, so this is parameter uncertainty.
    noise_sigma: standard deviation of Gaussian noise on the measured x and y [m].
    """

    kinematic_amp: float = 0.0
    dynamic_amp: float = 0.0
    slip_ratio: float = 0.0
    lateral_slip_gain: float = 0.0
    payload_kg: float = 0.0
    noise_sigma: float = 0.0

    def __post_init__(self) -> None:
        for name, value in self.__dict__.items():
            if not np.isfinite(value) or value < 0:
                raise ValueError(f"disturbance {name} must be a finite number >= 0, got {value}")
        if self.slip_ratio >= 1:
            raise ValueError(f"slip_ratio must be < 1, got {self.slip_ratio}")

    @property
    def acts_on_plant(self) -> bool:
        return bool(self.kinematic_amp or self.dynamic_amp or self.slip_ratio or self.lateral_slip_gain)

    def delta(self, t: float, state: np.ndarray, robot: RobotParams) -> np.ndarray:
        """The eq. 12 uncertainty vector [..., (delta_x, delta_y, delta_v, delta_w)] at time t."""
        psi, u, w = state[..., PSI], state[..., U], state[..., W]
        c, s = np.cos(psi), np.sin(psi)
        out = np.zeros(state.shape[:-1] + (4,))
        lateral = self.kinematic_amp * np.sin(t) + self.lateral_slip_gain * u * w
        out[..., 0] = -lateral * s
        out[..., 1] = lateral * c
        out[..., 2] = self.dynamic_amp * (2 * np.sin(t) + np.cos(t))
        out[..., 3] = self.dynamic_amp * (2 * np.cos(t) - np.sin(t))
        if self.slip_ratio:
            a1, a2, _, a4, a5, a6 = robot.alpha
            half = robot.track / 2
            v_left, v_right = u - w * half, u + w * half
            slip_left, slip_right = -self.slip_ratio * v_left, -self.slip_ratio * v_right
            out[..., 2] += a4 / (2 * a1) * (slip_left + slip_right)
            out[..., 3] += a6 / (a2 * robot.track) * (slip_right - slip_left) - a5 / a2 * lateral
        return out


PRESETS: dict[str, Disturbance] = {
    "none": Disturbance(),
    "kinematic": Disturbance(kinematic_amp=1.5),
    "dynamic": Disturbance(dynamic_amp=1.0),
    "paper": Disturbance(kinematic_amp=1.5, dynamic_amp=1.0),
    "slip": Disturbance(slip_ratio=0.2, lateral_slip_gain=0.05),
    "payload": Disturbance(payload_kg=0.4),
    "sand": Disturbance(slip_ratio=0.2, lateral_slip_gain=0.05, payload_kg=0.4),
}


def parse_disturbance(spec: str, noise_sigma: float | None = None) -> Disturbance:
    """'paper', 'none', 'slip+payload', ...: presets joined with '+' add their amplitudes."""
    total = Disturbance()
    for part in spec.split("+"):
        name = part.strip()
        if name not in PRESETS:
            raise InputError(f"unknown disturbance '{name}' (known: {', '.join(PRESETS)}; join with '+')")
        preset = PRESETS[name]
        total = Disturbance(**{k: getattr(total, k) + getattr(preset, k) for k in total.__dict__})
    if noise_sigma is not None:
        total = replace(total, noise_sigma=noise_sigma)
    return total
