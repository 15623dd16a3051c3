"""The robot of one variation: the spec's distributions drawn around the nominal robot.

Variation v of seed s draws from numpy's generator seeded with (s, v), parameters in sorted key
order, so variation v is the same robot whichever path, disturbance, controller or batch it runs
in: controllers are compared on the same robots (paired), and a resumed sweep redraws the same.
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..model import PhysicalParams, RobotParams, WheelLoopGains, alpha_from_physical
from ..robots import load_robot
from .spec import LOOP_KEYS, MOTOR_KEYS, PHYSICAL_KEYS, Distribution, SweepSpec

MIN_FACTOR = 0.05  # a relative draw never scales a parameter below 5 % of nominal (nor flips its sign)


@dataclass(frozen=True)
class Variation:
    index: int
    seed: int
    factors: dict[str, float]  # relative keys: the factor applied; payload_kg: the kg added
    alpha_factors: tuple[float, ...] | None
    noise_seed: int

    def physical(self, base: PhysicalParams, extra_payload_kg: float = 0.0) -> PhysicalParams:
        """The varied physical robot, with its payload (and a disturbance's) in the mass."""
        phys = replace(base, **{k: getattr(base, k) * self.factors[k] for k in PHYSICAL_KEYS if k in self.factors})
        motor = replace(base.motor, **{k: getattr(base.motor, k) * self.factors[k] for k in MOTOR_KEYS
                                       if k in self.factors})
        phys = replace(phys, motor=motor)
        return phys.with_payload(self.factors.get("payload_kg", 0.0) + extra_payload_kg)

    def wheel_loop(self, base: WheelLoopGains) -> WheelLoopGains:
        return replace(base, **{k: getattr(base, k) * self.factors[k] for k in LOOP_KEYS if k in self.factors})

    def robot(self, spec: SweepSpec, extra_payload_kg: float = 0.0, robot_name: str | None = None) -> RobotParams:
        """The true plant of eq. 12 for this variation of `robot_name` (default the spec's first robot):
        eq. 13 from the varied body, motors and wheel loop of a physical robot file; an identified
        set's alpha as it is (the physical keys and payload_kg do not act on it)."""
        base = load_robot(robot_name or spec.robot)
        if base.physical is not None and base.wheel_loop is not None and base.identified_alpha is None:
            phys = self.physical(base.physical, extra_payload_kg)
            alpha = tuple(float(v) for v in alpha_from_physical(phys, self.wheel_loop(base.wheel_loop)))
            robot = replace(base.params(), alpha=alpha, wheel_radius=phys.wheel_radius, track=phys.track,  # type: ignore[arg-type]
                            name=f"{base.name}-v{self.index}")
        else:
            robot = base.params(extra_payload_kg)
        if self.alpha_factors is not None:
            alpha = tuple(a * f for a, f in zip(robot.alpha, self.alpha_factors))
            robot = replace(robot, alpha=alpha)  # type: ignore[arg-type]
        return robot


def _draw(dist: Distribution, rng: np.random.Generator, size: int | None = None) -> np.ndarray:
    if dist.kind == "normal":
        return np.clip(rng.normal(0.0, dist.sigma, size), -3 * dist.sigma, 3 * dist.sigma)
    return rng.uniform(dist.low, dist.high, size)


def draw_variation(spec: SweepSpec, seed: int, index: int) -> Variation:
    rng = np.random.default_rng([seed, index])
    factors: dict[str, float] = {}
    alpha_factors = None
    for key, dist in sorted(spec.variation.items()):
        if key == "alpha":
            alpha_factors = tuple(float(v) for v in np.maximum(1.0 + _draw(dist, rng, 6), MIN_FACTOR))
        elif key == "payload_kg":
            factors[key] = max(0.0, float(_draw(dist, rng)))
        else:
            factors[key] = max(MIN_FACTOR, 1.0 + float(_draw(dist, rng)))
    noise_seed = int(np.random.SeedSequence([seed, index, 1]).generate_state(1)[0])
    return Variation(index, seed, factors, alpha_factors, noise_seed)
