"""What every tracking controller sees and returns; all arrays are batched over robots (shape (n,))."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from ..trajectories import Reference


@dataclass(frozen=True)
class Observation:
    """What the robot measures: the point h (noisy), heading, and body velocities."""

    x_h: np.ndarray
    y_h: np.ndarray
    psi: np.ndarray
    u: np.ndarray
    w: np.ndarray


@dataclass
class Command:
    """Velocity references for the robot's wheel loops, plus what the controller wants logged."""

    u: np.ndarray
    w: np.ndarray
    diagnostics: dict[str, np.ndarray] = field(default_factory=dict)


class Controller(Protocol):
    name: str

    def reset(self, n: int) -> None:
        """Forget all state; prepare for n robots."""

    def step(self, t: float, obs: Observation, ref: Reference, dt: float) -> Command:
        """One control period: the command to hold for the next dt seconds."""
