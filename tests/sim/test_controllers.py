import numpy as np
import pytest

from wmrfil.controllers import AdaptiveDynamicController, KinematicController, PidController, PidGains, make_controller
from wmrfil.disturbances import parse_disturbance
from wmrfil.experiments import Scenario, evaluate, run_case
from wmrfil.model import PlantKind, robot_by_name
from wmrfil.sim import SimConfig, simulate
from wmrfil.trajectories import Circle, Line, trajectory_by_name


def test_kinematic_law_converges_on_the_circle_with_the_ideal_plant():
    case = run_case("kinematic", Circle(), Scenario(plant=PlantKind.KINEMATIC))
    assert case.metrics.final_error_m < 0.01  # eq. 41's promise: the error goes to zero
    err = case.sim.distance_error()[:, 0]
    assert err[-50:].max() < 0.01  # and stays there over the last 5 s


def test_kinematic_law_leaves_an_error_on_the_dynamic_plant():
    ideal = run_case("kinematic", Circle(), Scenario(plant=PlantKind.KINEMATIC)).metrics
    real = run_case("kinematic", Circle(), Scenario(plant=PlantKind.DYNAMIC)).metrics
    assert real.final_error_m > 5 * ideal.final_error_m  # the lag of the wheel loops and alpha4 > 1


def test_adaptive_dynamic_compensation_removes_the_speed_deficit_on_the_line():
    # the earlier robot, alpha4 = 1.15: commanding u gives u/1.15; the line asks 1.41 m/s, so the
    # kinematic law (correction saturated at 0.1 m/s) falls behind for good, the dynamic
    # compensation does not. (On the default robot, alpha4 = 1.02, the law keeps up: README.)
    old = Scenario(robot_name="table2-kpt50")
    kin = run_case("kinematic", Line(), old).metrics
    ada = run_case("adaptive", Line(), old).metrics
    assert kin.final_error_m > 1.0
    assert ada.final_error_m < 0.2 * kin.final_error_m


def test_adaptive_estimates_stay_in_their_projection_box():
    robot = robot_by_name("table2")
    ctrl = AdaptiveDynamicController(robot.a, robot.alpha, robot.limits)
    simulate(SimConfig(trajectory_by_name("lemniscate"), robot, disturbance=parse_disturbance("paper"),
                       duration=60), ctrl)
    theta0 = np.asarray(robot.alpha)
    for i in (0, 1, 3, 5):
        assert 0.2 * theta0[i] - 1e-12 <= ctrl.theta[0, i] <= 5 * theta0[i] + 1e-12


def test_pid_has_no_steady_error_on_the_line_with_the_ideal_plant():
    # the integral removes the lag of the partial feed-forward kd/(1+kd)
    m = run_case("pid", Line(), Scenario(plant=PlantKind.KINEMATIC, duration=80)).metrics
    assert m.final_error_m < 0.02


def test_pid_literal_negative_integral_gain_drifts_away():
    robot = robot_by_name("table2")
    runs = {}
    for ki in (0.253, -0.253):
        cfg = SimConfig(Line(), robot, plant=PlantKind.KINEMATIC, duration=150)
        runs[ki] = simulate(cfg, PidController(robot.a, robot.limits, PidGains(ki=ki))).distance_error()[-1, 0]
    assert runs[-0.253] > 10 * runs[0.253]


def test_batched_robots_run_like_single_ones():
    robot = robot_by_name("table2")
    single = simulate(SimConfig(Circle(), robot, duration=5), make_controller("adaptive", robot))
    batch = simulate(SimConfig(Circle(), robot, duration=5, n_robots=3), make_controller("adaptive", robot))
    for i in range(3):
        assert np.allclose(batch.states[:, i], single.states[:, 0], atol=1e-12)


def test_noise_is_seeded():
    a = run_case("kinematic", Circle(), Scenario(disturbance=parse_disturbance("none", 0.05), seed=3))
    b = run_case("kinematic", Circle(), Scenario(disturbance=parse_disturbance("none", 0.05), seed=3))
    c = run_case("kinematic", Circle(), Scenario(disturbance=parse_disturbance("none", 0.05), seed=4))
    assert a.metrics.iae == b.metrics.iae != c.metrics.iae


def test_limits_bound_every_command():
    case = run_case("pid", trajectory_by_name("lemniscate"), Scenario(disturbance=parse_disturbance("paper")))
    assert np.abs(case.sim.commands[..., 0]).max() <= 1.75 + 1e-12
    assert np.abs(case.sim.commands[..., 1]).max() <= 1.75 + 1e-12


def test_unknown_controller():
    with pytest.raises(ValueError, match="unknown controller 'mpc'"):
        make_controller("mpc", robot_by_name("table2"))
