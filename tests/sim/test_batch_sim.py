"""The batched simulator (compiled kernels) against the reference `simulate`, to 1e-9."""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from wmrfil.batch_sim import BatchPlant, noise_per_run, run_batch, run_like_simulate
from wmrfil.controllers import make_controller
from wmrfil.disturbances import parse_disturbance
from wmrfil.model import PlantKind, alpha_from_physical, robot_by_name
from wmrfil.protocol.messages import CONTROL_PERIOD_S
from wmrfil.robots import load_robot
from wmrfil.sim import SimConfig, simulate
from wmrfil.trajectories import trajectory_by_name

TOL = 1e-9
NOMINAL = robot_by_name("table2")


def _config(plant: str, disturbance: str, path: str = "lemniscate", robot: str = "table2", **kw: object) -> SimConfig:
    dist = parse_disturbance(disturbance, 0.01)
    return SimConfig(trajectory_by_name(path), robot_by_name(robot, dist.payload_kg), nominal=robot_by_name(robot),
                     plant=PlantKind(plant), disturbance=dist, seed=3, **kw)  # type: ignore[arg-type]


# The adaptive dynamic controller on the kinematic plant is left out: it is chaotic there (the
# reference itself moves metres when its start moves by 1e-15), so no second implementation can
# be held to 1e-9 on it; on the dynamic plant, where it belongs, it is tested.
CASES = [(p, c) for p in ("kinematic", "dynamic") for c in ("pid", "kinematic", "adaptive", "proposed")
         if (p, c) != ("kinematic", "adaptive")]


@pytest.mark.parametrize("plant,controller", CASES)
@pytest.mark.parametrize("disturbance", ["none", "paper+slip", "sand"])
def test_batch_equals_simulate(plant: str, controller: str, disturbance: str) -> None:
    cfg = _config(plant, disturbance, n_robots=2, duration=15.0)
    ref = simulate(cfg, make_controller(controller, NOMINAL))
    got = run_like_simulate(cfg, make_controller(controller, NOMINAL))
    assert got.states is not None
    assert np.abs(got.states - ref.states).max() < TOL
    assert np.abs(got.error - ref.distance_error()).max() < TOL
    effort = np.abs(ref.commands).sum(axis=(0, 2)) * cfg.control_period
    assert np.abs(got.effort - effort).max() < 1e-9 * max(1.0, float(effort.max()))
    # the result moved: a wrong kernel could not pass by standing still
    assert np.abs(ref.states[-1, :, :2]).max() > 0.1


def test_each_row_its_own_robot_disturbance_and_seed() -> None:
    """A batch of different robots, disturbances and seeds equals one `simulate` per row."""
    table2 = load_robot("table2")
    assert table2.physical is not None and table2.wheel_loop is not None
    varied = replace(table2.physical, mass=4.2, track=0.27)
    robots = [NOMINAL, replace(NOMINAL, alpha=tuple(alpha_from_physical(varied, table2.wheel_loop)), a=0.25, track=0.27),
              robot_by_name("pioneer3dx")]
    dists = [parse_disturbance("paper", 0.02), parse_disturbance("slip", 0.0), parse_disturbance("dynamic+slip", 0.05)]
    seeds = [11, 12, 13]
    path = trajectory_by_name("circle")
    steps = 150
    for plant in (PlantKind.KINEMATIC, PlantKind.DYNAMIC):
        batch = run_batch(make_controller("proposed", NOMINAL), path.sample(np.arange(steps + 1) * 0.1),
                          BatchPlant.of(plant, robots, dists), NOMINAL.limits, steps,
                          noise=noise_per_run(seeds, [d.noise_sigma for d in dists], steps), keep_states=True)
        assert batch.states is not None
        for j, (robot, dist, seed) in enumerate(zip(robots, dists, seeds)):
            ref = simulate(SimConfig(path, robot, nominal=NOMINAL, plant=plant, disturbance=dist, seed=seed,
                                     duration=steps * CONTROL_PERIOD_S), make_controller("proposed", NOMINAL))
            assert np.abs(batch.states[:, j] - ref.states[:, 0]).max() < TOL, (plant, j)
        # the rows differ from each other: the per-row parameters were used
        assert np.abs(batch.states[-1, 0, :2] - batch.states[-1, 1, :2]).max() > 1e-3


def test_fast_spin_takes_the_libm_path() -> None:
    """A robot spinning beyond the kernel's small-angle series (600 rad/s, 12 rad per
    substep, where the series is far off) is integrated with libm."""
    # on the earlier robot: the default's alpha3/alpha1 w^2 (5700 m/s^2 at 600 rad/s) makes the
    # u-w coupling so stiff there that RK4 at 20 ms diverges in both implementations alike
    cfg = _config("dynamic", "paper", path="circle", robot="table2-kpt50", n_robots=1, duration=2.0,
                  initial_state=(0.0, 0.0, 0.0, 0.5, 600.0))
    ref = simulate(cfg, make_controller("pid", cfg.nominal))
    got = run_like_simulate(cfg, make_controller("pid", cfg.nominal))
    assert got.states is not None
    assert abs(ref.states[1, 0, 4]) > 16  # it did spin past the series' range over the first period
    assert np.abs(got.states - ref.states).max() < TOL
