"""Runs of controllers on paths with their metrics: the library API under `host-tool sim|compare`."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .controllers import make_controller
from .disturbances import Disturbance
from .logs import Column, RunLog, write_log as write_run_log
from .metrics import TrackingMetrics, step_response, tracking_metrics
from .model import PSI, U, W, X_H, Y_H, PlantKind, RobotParams
from .robots import DEFAULT_ROBOT, Robot, load_robot
from .sim import SimConfig, SimResult, simulate
from .trajectories import Step, Trajectory


@dataclass(frozen=True)
class Scenario:
    """Everything about a run except the controller and the path."""

    plant: PlantKind = PlantKind.DYNAMIC
    disturbance: Disturbance = Disturbance()
    robot_name: str = DEFAULT_ROBOT  # a built-in robot or a robot file path
    duration: float | None = None
    seed: int = 0

    def robot_file(self) -> Robot:
        return load_robot(self.robot_name)

    def true_robot(self) -> RobotParams:
        return self.robot_file().params(self.disturbance.payload_kg)

    def nominal_robot(self) -> RobotParams:
        return self.robot_file().params()


@dataclass
class CaseResult:
    controller: str
    trajectory: str
    metrics: TrackingMetrics
    sim: SimResult

    def as_dict(self) -> dict[str, object]:
        return {"controller": self.controller, "trajectory": self.trajectory, **self.metrics.as_dict()}


def evaluate(sim: SimResult, trajectory: Trajectory) -> TrackingMetrics:
    """Metrics of one robot's run (robot 0 of the batch)."""
    err = sim.distance_error()[:, 0]
    m = tracking_metrics(sim.t[:-1], err[:-1], sim.commands[:, 0], sim.control_period, err[-1])
    if isinstance(trajectory, Step):
        levels, times = trajectory.levels, trajectory.times
        ends = (*times[1:], float(sim.t[-1]) + sim.control_period)
        y = sim.states[:, 0, Y_H]
        m.steps.extend(step_response(sim.t, y, t0, t1, levels[i], levels[i + 1])
                       for i, (t0, t1) in enumerate(zip(times, ends)) if t0 < sim.t[-1])
    return m


def run_case(controller: str, trajectory: Trajectory, scenario: Scenario) -> CaseResult:
    nominal = scenario.nominal_robot()
    config = SimConfig(trajectory=trajectory, robot=scenario.true_robot(), nominal=nominal, plant=scenario.plant,
                       disturbance=scenario.disturbance, duration=scenario.duration, seed=scenario.seed,
                       robot_file=scenario.robot_file() if scenario.plant is PlantKind.EMULATED else None)
    sim = simulate(config, make_controller(controller, nominal))
    return CaseResult(controller, trajectory.name, evaluate(sim, trajectory), sim)


DIAGNOSTIC_UNITS = {"kx": "1/s", "ky": "1/s", "beta_norm": "1", "mrac_error": "m"}


def sim_log(result: CaseResult) -> RunLog:
    """One row per control instant k (docs/timing.md R1): the reference, the true state (the point
    h, heading, speeds) and its measurement at t_k, the command computed from them, diagnostics."""
    sim = result.sim
    k = slice(0, len(sim.t) - 1)
    s = sim.states[k, 0]
    cols = [Column("t", "s", sim.t[k]), Column("x_ref", "m", sim.reference.x_ref[k]),
            Column("y_ref", "m", sim.reference.y_ref[k]),
            Column("x_h", "m", s[:, X_H]), Column("y_h", "m", s[:, Y_H]), Column("psi", "rad", s[:, PSI]),
            Column("u", "m/s", s[:, U]), Column("w", "rad/s", s[:, W]),
            Column("x_h_meas", "m", sim.measured[k, 0, 0]), Column("y_h_meas", "m", sim.measured[k, 0, 1]),
            Column("u_cmd", "m/s", sim.commands[k, 0, 0]), Column("w_cmd", "rad/s", sim.commands[k, 0, 1]),
            Column("distance_error", "m", sim.distance_error()[k, 0])]
    cols += [Column(key, DIAGNOSTIC_UNITS.get(key, "1"), sim.diagnostics[key][k, 0]) for key in sorted(sim.diagnostics)]
    return RunLog(tuple(cols))


def write_log(result: CaseResult, path: str | Path) -> None:
    write_run_log(sim_log(result), path)


def finite(value: object) -> bool:
    return isinstance(value, float) and bool(np.isfinite(value))
