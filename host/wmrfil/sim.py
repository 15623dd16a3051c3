"""Closed-loop simulation: controller at a fixed period, plant integrated with finer RK4 steps.

Batched: n robots run at once on the same path (each row its own noise draw); one robot is n = 1.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from .control_law import limit_command
from .controllers.base import Controller, Observation
from .disturbances import Disturbance
from .emulated_plant import EmulatedPlant
from .model import PSI, STATE_SIZE, U, W, X_H, Y_H, PlantKind, RobotParams, dynamic_derivative, kinematic_derivative
from .protocol.messages import CONTROL_PERIOD_S
from .trajectories import Reference, Trajectory

if TYPE_CHECKING:
    from .robots import Robot


@dataclass(frozen=True)
class SimConfig:
    trajectory: Trajectory
    robot: RobotParams  # the true plant (payload included)
    nominal: RobotParams | None = None  # what the controllers are told; default: the true robot
    plant: PlantKind = PlantKind.DYNAMIC
    disturbance: Disturbance = field(default_factory=Disturbance)
    duration: float | None = None  # default: the path's own
    control_period: float = CONTROL_PERIOD_S  # the firmware's (protocol/wmr.toml)
    plant_step: float = 0.02
    seed: int = 0
    n_robots: int = 1
    initial_state: tuple[float, float, float, float, float] = (0.0, 0.0, 0.0, 0.0, 0.0)
    robot_file: "Robot | None" = None  # the robot file, for PlantKind.EMULATED

    def __post_init__(self) -> None:
        if not self.control_period > 0 or not self.plant_step > 0:
            raise ValueError("control period and plant step must be > 0")
        if self.plant_step > self.control_period + 1e-12:
            raise ValueError("the plant step must not exceed the control period")
        if self.duration is not None and not self.duration > 0:
            raise ValueError(f"duration must be > 0 s, got {self.duration}")
        if self.n_robots < 1:
            raise ValueError("n_robots must be >= 1")
        if self.plant is PlantKind.EMULATED and (self.robot_file is None or any(self.initial_state)):
            raise ValueError("the emulated plant needs the robot file and starts at rest at the origin")

    @property
    def steps(self) -> int:
        return int(round((self.duration or self.trajectory.default_duration) / self.control_period))


@dataclass
class SimResult:
    """Samples at the control instants t_k = k Ts, k = 0..K (states) and k = 0..K-1 (commands)."""

    t: np.ndarray  # (K+1,)
    states: np.ndarray  # (K+1, n, 5) true states
    reference: Reference  # at t
    commands: np.ndarray  # (K, n, 2) limited (u_cmd, w_cmd) applied to the plant
    measured: np.ndarray  # (K, n, 2) measured (x, y) the controller saw
    diagnostics: dict[str, np.ndarray]  # (K, n) each
    control_period: float

    def distance_error(self) -> np.ndarray:
        """(K+1, n): distance from the point h to the reference point."""
        return np.hypot(self.reference.x_ref[:, None] - self.states[:, :, X_H],
                        self.reference.y_ref[:, None] - self.states[:, :, Y_H])


def _rk4_step(deriv, state: np.ndarray, h: float) -> np.ndarray:  # type: ignore[no-untyped-def]
    k1 = deriv(0.0, state)
    k2 = deriv(h / 2, state + h / 2 * k1)
    k3 = deriv(h / 2, state + h / 2 * k2)
    k4 = deriv(h, state + h * k3)
    return state + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


class Plant:
    """The true robot under its disturbances, advanced over one control period."""

    def __init__(self, config: SimConfig) -> None:
        self.kind = config.plant
        self.robot = config.robot
        self.alpha = np.asarray(config.robot.alpha)
        self.disturbance = config.disturbance
        self.substeps = max(1, int(round(config.control_period / config.plant_step)))

    def sensed(self, state: np.ndarray) -> np.ndarray:
        """(n, 3): the pose (x_h, y_h, psi) the controller measures (before noise): the true one."""
        return state[:, :3]

    def advance(self, state: np.ndarray, command: np.ndarray, t0: float, period: float) -> np.ndarray:
        h = period / self.substeps
        robot, dist, alpha, a = self.robot, self.disturbance, self.alpha, self.robot.a
        disturbed = dist.acts_on_plant
        if self.kind is PlantKind.KINEMATIC:
            state = state.copy()
            state[:, U], state[:, W] = command[:, 0], command[:, 1]
        for i in range(self.substeps):
            ti = t0 + i * h
            if self.kind is PlantKind.KINEMATIC:
                def deriv(dt: float, s: np.ndarray) -> np.ndarray:
                    return kinematic_derivative(s, a, dist.delta(ti + dt, s, robot) if disturbed else None)
            else:
                def deriv(dt: float, s: np.ndarray) -> np.ndarray:
                    return dynamic_derivative(s, command, alpha, a, dist.delta(ti + dt, s, robot) if disturbed else None)
            state = _rk4_step(deriv, state, h)
        return state


def simulate(config: SimConfig, controller: Controller) -> SimResult:
    n, steps, ts = config.n_robots, config.steps, config.control_period
    t = np.arange(steps + 1) * ts
    ref = config.trajectory.sample(t)
    plant: Plant | EmulatedPlant
    if config.plant is PlantKind.EMULATED:
        if config.robot_file is None:
            raise RuntimeError("invariant broken: config.robot_file is None")
        plant = EmulatedPlant(config.robot_file, config.disturbance, config.n_robots, config.control_period)
    else:
        plant = Plant(config)
    rng = np.random.default_rng(config.seed)
    limits = config.robot.limits
    state = np.tile(np.asarray(config.initial_state, dtype=float), (n, 1))
    states = np.empty((steps + 1, n, STATE_SIZE))
    commands = np.empty((steps, n, 2))
    measured = np.empty((steps, n, 2))
    diagnostics: dict[str, np.ndarray] = {}
    controller.reset(n)
    prev = np.zeros((n, 2))
    sigma = config.disturbance.noise_sigma
    for k in range(steps):
        states[k] = state
        noise = rng.normal(0.0, sigma, (n, 2)) if sigma > 0 else 0.0
        pose = plant.sensed(state)
        meas = pose[:, :2] + noise
        measured[k] = meas
        ref_k = Reference(t[k], ref.x_ref[k], ref.y_ref[k], ref.x_ref_dot[k], ref.y_ref_dot[k], ref.x_ref_ddot[k],
                          ref.y_ref_ddot[k])
        obs = Observation(meas[:, 0], meas[:, 1], pose[:, 2], state[:, U], state[:, W])
        cmd = controller.step(float(t[k]), obs, ref_k, ts)
        u, w = limit_command(cmd.u, cmd.w, prev[:, 0], prev[:, 1], limits, ts)
        prev = np.stack([u, w], axis=-1)
        commands[k] = prev
        for key, value in cmd.diagnostics.items():
            diagnostics.setdefault(key, np.full((steps, n), np.nan))[k] = value
        state = plant.advance(state, prev, float(t[k]), ts)
    states[steps] = state
    return SimResult(t, states, ref, commands, measured, diagnostics, ts)
