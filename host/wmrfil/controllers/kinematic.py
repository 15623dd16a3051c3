"""The fixed-gain kinematic controller of Martins et al. (paper eq. 41)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..control_law import SATURATION, kinematic_law
from ..protocol.params import default_params
from ..trajectories import Reference
from .base import Command, Observation

_DEFINITION = default_params()  # the protocol's parameter defaults, read once


@dataclass(frozen=True)
class KinematicGains:
    """kx, ky: by default the firmware's fixed gains, protocol/wmr.toml's kx, ky defaults (read from
    the generated parameter table), which are the default robot's tuning by tools/tune_baselines.py
    (docs/baselines.md); another robot's own tuning is models/R/baselines.json
    (controllers.baseline_tuning). lx = ly: the paper's saturation."""

    kx: float = _DEFINITION["kx"]
    ky: float = _DEFINITION["ky"]
    lx: float = SATURATION
    ly: float = SATURATION

    def __post_init__(self) -> None:
        for name in ("kx", "ky", "lx", "ly"):
            if not getattr(self, name) > 0:
                raise ValueError(f"kinematic gain {name} must be > 0, got {getattr(self, name)}")


class KinematicController:
    name = "kinematic"

    def __init__(self, a: float, gains: KinematicGains | None = None) -> None:
        self.a = a
        self.gains = gains or KinematicGains()

    def reset(self, n: int) -> None:
        pass

    def step(self, t: float, obs: Observation, ref: Reference, dt: float) -> Command:
        g = self.gains
        u, w = kinematic_law(ref.x_ref - obs.x_h, ref.y_ref - obs.y_h, obs.psi, ref.x_ref_dot, ref.y_ref_dot,
                             g.kx, g.ky, g.lx, g.ly, self.a)
        n = obs.x_h.shape
        return Command(u, w, {"kx": np.full(n, g.kx), "ky": np.full(n, g.ky)})
