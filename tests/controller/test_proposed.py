"""The proposed controller in the simulator: registry, the u_a sum, batching, and what MRAC adds."""
from __future__ import annotations

import numpy as np
import pytest

from wmrfil.control_law import kinematic_law, point_velocity_to_command
from wmrfil.controllers import CONTROLLER_NAMES, Observation, make_controller
from wmrfil.controllers.proposed import ProposedController, load_gain_model
from wmrfil.disturbances import Disturbance
from wmrfil.experiments import Scenario, run_case
from wmrfil.model import robot_by_name
from wmrfil.sim import SimConfig, simulate
from wmrfil.trajectories import Circle, Line


def test_proposed_is_registered() -> None:
    assert "proposed" in CONTROLLER_NAMES
    assert isinstance(make_controller("proposed", robot_by_name("table2")), ProposedController)


def test_command_is_kinematic_law_plus_inverse_jacobian_of_u_a() -> None:
    robot = robot_by_name("table2")
    c = ProposedController(robot.a, robot.limits)
    c.reset(3)
    rng = np.random.default_rng(0)
    c.mrac.beta1 = rng.normal(0, 0.3, (3, 2, 2))
    c.mrac.beta2 = rng.normal(0, 0.3, (3, 2, 2))
    obs = Observation(*(rng.normal(0, 1, 3) for _ in range(5)))
    ref = Circle().sample(np.float64(1.3))
    beta1, beta2 = c.mrac.beta1.copy(), c.mrac.beta2.copy()
    cmd = c.step(1.3, obs, ref, 0.1)
    k = load_gain_model().forward(np.stack(np.broadcast_arrays(ref.x_ref, ref.y_ref, ref.psi_ref, obs.x_h, obs.y_h, obs.psi), -1))
    u_k, w_k = kinematic_law(ref.x_ref - obs.x_h, ref.y_ref - obs.y_h, obs.psi, ref.x_ref_dot, ref.y_ref_dot, k[:, 0], k[:, 1], 0.1, 0.1,
                             robot.a)
    z = np.stack([obs.x_h - ref.x_ref, obs.y_h - ref.y_ref], -1)
    r = np.broadcast_to(np.array([ref.x_ref_dot, ref.y_ref_dot]), (3, 2))
    u_a = np.einsum("nij,nj->ni", beta1, z) + np.einsum("nij,nj->ni", beta2, r)
    du, dw = point_velocity_to_command(u_a[:, 0], u_a[:, 1], obs.psi, robot.a)
    np.testing.assert_allclose(cmd.u, u_k + du, atol=1e-12)
    np.testing.assert_allclose(cmd.w, w_k + dw, atol=1e-12)
    np.testing.assert_allclose(cmd.diagnostics["kx"], k[:, 0])


def test_batched_robots_match_single_runs() -> None:
    """One controller for 3 robots gives each the commands its own controller would (state per robot)."""
    robot = robot_by_name("table2")
    batched = ProposedController(robot.a, robot.limits)
    batched.reset(3)
    singles = [ProposedController(robot.a, robot.limits) for _ in range(3)]
    for c in singles:
        c.reset(1)
    rng = np.random.default_rng(4)
    path = Circle()
    for k in range(60):
        ref = path.sample(np.float64(0.1 * k))
        obs = Observation(*(ref.x_ref + rng.normal(0, 0.3, 3), ref.y_ref + rng.normal(0, 0.3, 3), rng.uniform(-3, 3, 3),
                            rng.uniform(0, 1, 3), rng.uniform(-1, 1, 3)))
        cmd = batched.step(0.1 * k, obs, ref, 0.1)
        for i, c in enumerate(singles):
            one = c.step(0.1 * k, Observation(*(np.array([getattr(obs, f)[i]]) for f in ("x_h", "y_h", "psi", "u", "w"))),
                         ref, 0.1)
            assert cmd.u[i] == pytest.approx(one.u[0], abs=1e-12) and cmd.w[i] == pytest.approx(one.w[0], abs=1e-12)
    assert np.abs(batched.mrac.beta1).max() > 0  # the adaptation did run


def test_mrac_removes_the_speed_shortfall_on_the_line() -> None:
    """The earlier table-2 robot reaches only u_cmd / alpha_4 = 0.87 u_cmd: on the 1.41 m/s line
    the kinematic law (corrections saturated at 0.1 m/s) falls behind; the MRAC's beta2 r term
    learns the missing feed-forward. Measured IAE: 18.2 without, 1.0 with. (The default robot's
    alpha4 = 1.056 leaves the law little to fall behind by: README, alpha4 sensitivity.)"""
    robot = robot_by_name("table2-kpt50")
    results = {}
    for use_mrac in (False, True):
        sim = simulate(SimConfig(trajectory=Line(), robot=robot), ProposedController(robot.a, robot.limits,
                                                                                      use_mrac=use_mrac))
        results[use_mrac] = float(sim.distance_error()[-50:, 0].mean())
    assert results[True] < 0.1 < results[False]


def test_compare_scenario_runs_proposed() -> None:
    case = run_case("proposed", Circle(), Scenario(duration=10.0))
    assert np.isfinite(case.metrics.iae) and case.metrics.mae < 0.5
    assert "beta_norm" in case.sim.diagnostics


@pytest.mark.parametrize("modification", ["sigma", "projection", "off"])
def test_every_modification_runs_the_paper_disturbance(modification: str) -> None:
    from wmrfil.controllers.mrac import MracGains
    robot = robot_by_name("table2")
    sim = simulate(SimConfig(trajectory=Circle(), robot=robot, disturbance=Disturbance(kinematic_amp=1.5,
                                                                                        dynamic_amp=1.0)),
                   ProposedController(robot.a, robot.limits, mrac=MracGains(modification=modification)))
    assert np.isfinite(sim.diagnostics["beta_norm"]).all()
