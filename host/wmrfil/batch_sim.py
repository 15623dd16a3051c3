"""The batched simulator: n robots, each with its own true parameters, disturbance and noise, tracking
one path (or one path per robot) under one controller, with the compiled plant kernels.

`simulate` (sim.py) stays the reference: `run_batch` reproduces it to 1e-9 (tests/sim/test_batch_sim.py)
and is what `host-tool sweep` and the bench's robot-steps/s figures run. Differences from `simulate`:
the true plant is given per robot (`BatchPlant`), the noise is drawn by the caller (per-run seeds
make a run's result independent of the batch it ran in) and controller diagnostics are not kept.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from .control_law import limit_command
from .controllers.base import Controller, Observation
from .disturbances import Disturbance
from .kernels import (A_ROW, DYNAMIC_AMP_ROW, KINEMATIC_AMP_ROW, LATERAL_SLIP_GAIN_ROW, PARAM_ROWS, SLIP_RATIO_ROW,
                      TRACK_ROW, advance_dynamic, advance_kinematic)
from .model import STATE_SIZE, Limits, PlantKind, RobotParams
from .protocol.messages import CONTROL_PERIOD_S
from .sim import SimConfig
from .trajectories import Reference


@dataclass(frozen=True)
class BatchPlant:
    """The true plant of each robot, laid out for the kernels: alpha (6, n), params (6, n) with
    kernels.PARAM_ROWS rows (a, track, kinematic_amp, dynamic_amp, slip_ratio, lateral_slip_gain)."""

    kind: PlantKind
    alpha: np.ndarray
    params: np.ndarray

    @property
    def n(self) -> int:
        return int(self.params.shape[1])

    @staticmethod
    def of(kind: PlantKind, robots: Sequence[RobotParams], disturbances: Sequence[Disturbance]) -> "BatchPlant":
        """One true robot and one disturbance per row (a payload is already in the robot's alpha)."""
        if len(robots) != len(disturbances) or not robots:
            raise ValueError("a batch needs one disturbance per robot, and at least one robot")
        if PlantKind(kind) is PlantKind.EMULATED:
            raise ValueError("the batched kernel runs the kinematic and dynamic plants; the emulated one is sim's")
        params = np.empty((PARAM_ROWS, len(robots)))
        params[A_ROW] = [r.a for r in robots]
        params[TRACK_ROW] = [r.track for r in robots]
        params[KINEMATIC_AMP_ROW] = [d.kinematic_amp for d in disturbances]
        params[DYNAMIC_AMP_ROW] = [d.dynamic_amp for d in disturbances]
        params[SLIP_RATIO_ROW] = [d.slip_ratio for d in disturbances]
        params[LATERAL_SLIP_GAIN_ROW] = [d.lateral_slip_gain for d in disturbances]
        alpha = np.ascontiguousarray(np.array([r.alpha for r in robots], dtype=float).T)
        return BatchPlant(PlantKind(kind), alpha, params)

    @staticmethod
    def uniform(config: SimConfig) -> "BatchPlant":
        """The plant `simulate(config)` runs: the same robot and disturbance in each of its n rows."""
        n = config.n_robots
        return BatchPlant.of(config.plant, [config.robot] * n, [config.disturbance] * n)


@dataclass
class BatchResult:
    """Samples at the control instants t_k = k Ts, k = 0..K."""

    t: np.ndarray  # (K+1,)
    error: np.ndarray  # (K+1, n) distance from h to the reference point
    effort: np.ndarray  # (n,) total control effort, sum (|u| + |w|) Ts (metrics.control_effort)
    states: np.ndarray | None  # (K+1, n, 5) when asked for
    control_period: float

    def iae(self) -> np.ndarray:
        """Per robot, as metrics.integral_errors computes it (samples k = 0..K-1)."""
        return np.abs(self.error[:-1]).sum(axis=0) * self.control_period

    def final_error(self) -> np.ndarray:
        return self.error[-1].copy()


def noise_like_simulate(seed: int, sigma: float, steps: int, n: int) -> np.ndarray | None:
    """The measurement noise simulate(config) draws: one generator, (n, 2) per step."""
    if sigma <= 0:
        return None
    return np.random.default_rng(seed).normal(0.0, sigma, (steps, n, 2))


def noise_per_run(seeds: Sequence[int], sigmas: Sequence[float], steps: int) -> np.ndarray | None:
    """(steps, n, 2): row j is what simulate draws for a single robot with seed_j and sigma_j."""
    if not any(s > 0 for s in sigmas):
        return None
    out = np.zeros((steps, len(seeds), 2))
    for j, (seed, sigma) in enumerate(zip(seeds, sigmas)):
        if sigma > 0:
            out[:, j, :] = np.random.default_rng(seed).normal(0.0, sigma, (steps, 2))
    return out


def run_batch(controller: Controller, reference: Reference, plant: BatchPlant, limits: Limits, steps: int,
              control_period: float = CONTROL_PERIOD_S, plant_step: float = 0.02, noise: np.ndarray | None = None,
              initial_state: Sequence[float] = (0.0, 0.0, 0.0, 0.0, 0.0), keep_states: bool = False) -> BatchResult:
    """`simulate`'s loop with the compiled plant; reference arrays are (K+1,) or (K+1, n)."""
    n, ts = plant.n, control_period
    substeps = max(1, int(round(ts / plant_step)))
    t = np.arange(steps + 1) * ts
    state = np.repeat(np.asarray(initial_state, dtype=float)[:, None], n, axis=1)  # (5, n), kernels' layout
    x, y, psi, u, w = state  # views: the kernels update them in place
    states = np.empty((steps + 1, n, STATE_SIZE)) if keep_states else None
    error = np.empty((steps + 1, n))
    effort = np.zeros(n)
    controller.reset(n)
    command = np.zeros((2, n))  # the limited command of the last period
    for k in range(steps):
        if states is not None:
            states[k] = state.T
        rx, ry = reference.x_ref[k], reference.y_ref[k]
        error[k] = np.hypot(rx - x, ry - y)
        # the controller gets copies it may keep
        mx, my = (x.copy(), y.copy()) if noise is None else (x + noise[k, :, 0], y + noise[k, :, 1])
        ref_k = Reference(t[k], rx, ry, reference.x_ref_dot[k], reference.y_ref_dot[k], reference.x_ref_ddot[k],
                          reference.y_ref_ddot[k])
        cmd = controller.step(float(t[k]), Observation(mx, my, psi.copy(), u.copy(), w.copy()), ref_k, ts)
        command[0], command[1] = limit_command(cmd.u, cmd.w, command[0], command[1], limits, ts)
        effort += (np.abs(command[0]) + np.abs(command[1])) * ts
        if plant.kind is PlantKind.KINEMATIC:
            advance_kinematic(state, command, plant.params, float(t[k]), ts, substeps)
        else:
            advance_dynamic(state, command, plant.alpha, plant.params, float(t[k]), ts, substeps)
    if states is not None:
        states[steps] = state.T
    error[steps] = np.hypot(reference.x_ref[steps] - x, reference.y_ref[steps] - y)
    return BatchResult(t, error, effort, states, ts)


def run_like_simulate(config: SimConfig, controller: Controller, keep_states: bool = True) -> BatchResult:
    """`simulate(config, controller)` through the batched path (the test's and the bench's entry)."""
    steps = config.steps
    ref = config.trajectory.sample(np.arange(steps + 1) * config.control_period)
    noise = noise_like_simulate(config.seed, config.disturbance.noise_sigma, steps, config.n_robots)
    return run_batch(controller, ref, BatchPlant.uniform(config), config.robot.limits, steps, config.control_period,
                     config.plant_step, noise, config.initial_state, keep_states)
