"""The eq.-12-level emulated robot (fil/eq12_plant.py) of the robot files that have only Martins'
identified parameters: its responses to duty steps are eq. 12 with the robot file's alpha,
checked against an independent integration (scipy's solve_ivp of model.dynamic_derivative, the
simulator's eq. 12, at rtol 1e-11) and, for a pure translation step, against eq. 12's closed form
u(t) = u_ref / alpha4 (1 - exp(-alpha4 t / alpha1)); and the firmware runs them (`track`)."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from wmrfil.errors import InputError
from wmrfil.disturbances import parse_disturbance
from wmrfil.fil.eq12_plant import Eq12Plant, Eq12RobotParams, make_plant
from wmrfil.fil.motor_plant import MotorPlantState
from wmrfil.model import dynamic_derivative
from wmrfil.robots import RobotFileError, load_robot, parse_robot

EQ12_ROBOTS = ("pioneer3dx", "pioneer3dx-nolaser", "pioneer3dx-laut2011", "khepera3")
TICK = 0.1
# RK4 at 2 ms against scipy at rtol 1e-11: the plant's error is ~1e-10; a one-tick (0.1 s) slip of
# the duty schedule, or a setpoint off by 1 %, moves u, w by > 1e-3
BOUND = 1e-7


def scipy_truth(robot_name: str, schedule: list[tuple[float, float]], dist: str = "none") -> np.ndarray:
    """[x_h, y_h, psi, u, w] after each tick of a schedule of (u_ref, w_ref), eq. 12 by solve_ivp."""
    robot = load_robot(robot_name).params()
    disturbance = parse_disturbance(dist)
    alpha = np.asarray(robot.alpha)
    state = np.zeros(5)
    out = []
    for k, (u_ref, w_ref) in enumerate(schedule):
        def f(t: float, s: np.ndarray) -> np.ndarray:
            return dynamic_derivative(s, np.array([u_ref, w_ref]), alpha, robot.a, disturbance.delta(t, s, robot))
        sol = solve_ivp(f, (k * TICK, (k + 1) * TICK), state, rtol=1e-11, atol=1e-13, method="DOP853")
        state = sol.y[:, -1]
        out.append(state.copy())
    return np.array(out)


def run_plant(robot_name: str, schedule: list[tuple[float, float]], dist: str = "none",
              reference: bool = False) -> np.ndarray:
    robot = load_robot(robot_name)
    params = robot.motor_robot()
    assert isinstance(params, Eq12RobotParams)
    plant = make_plant(params, parse_disturbance(dist), MotorPlantState(x_c=-robot.a))
    assert isinstance(plant, Eq12Plant)
    kff, r, d = params.kff, robot.wheel_radius, robot.track
    out = []
    for u_ref, w_ref in schedule:
        # the firmware's feed-forward wheel loop: duty = kff x the wheel's speed target
        duty_l, duty_r = kff * (u_ref - w_ref * d / 2) / r, kff * (u_ref + w_ref * d / 2) / r
        (plant.advance_reference if reference else plant.advance)(duty_l, duty_r, TICK)
        st = plant.state
        x_h, y_h = plant.point_h()
        out.append([x_h, y_h, st.psi, st.u, st.w])
    return np.array(out)


STEPS = [(0.5, 0.0)] * 15 + [(0.5, 1.0)] * 15 + [(-0.3, -1.5)] * 10 + [(1.6, 0.4)] * 10


@pytest.mark.parametrize("robot", EQ12_ROBOTS)
def test_step_responses_are_eq12_with_the_robot_files_alpha(robot):
    got, truth = run_plant(robot, STEPS), scipy_truth(robot, STEPS)
    assert np.max(np.abs(got - truth)) < BOUND
    # the same duties with the setpoints 1 % off are far outside the bound (the check can fail)
    off = scipy_truth(robot, [(1.01 * u, 1.01 * w) for u, w in STEPS])
    assert np.max(np.abs(got - off)) > 100 * BOUND


@pytest.mark.parametrize("robot", ("pioneer3dx", "khepera3"))
def test_translation_step_is_the_first_order_closed_form(robot):
    a1, _, _, a4, _, _ = load_robot(robot).alpha()
    got = run_plant(robot, [(0.5, 0.0)] * 20)
    t = TICK * np.arange(1, 21)
    closed = 0.5 / a4 * (1 - np.exp(-a4 * t / a1))
    assert np.max(np.abs(got[:, 3] - closed)) < BOUND and np.max(np.abs(got[:, 4])) == 0.0
    x_closed = 0.5 / a4 * (t - a1 / a4 * (1 - np.exp(-a4 * t / a1)))  # the integral: h moves along x
    assert np.max(np.abs(got[:, 0] - x_closed)) < BOUND


@pytest.mark.parametrize("dist", ["paper", "slip"])
def test_disturbances_are_the_simulators(dist):
    got, truth = run_plant("pioneer3dx", STEPS, dist), scipy_truth("pioneer3dx", STEPS, dist)
    assert np.max(np.abs(got - truth)) < BOUND
    assert np.max(np.abs(got - scipy_truth("pioneer3dx", STEPS))) > 0.1  # the disturbance acts


def test_compiled_plant_equals_its_plain_python_reference():
    got = run_plant("khepera3", STEPS, "paper+slip")
    ref = run_plant("khepera3", STEPS, "paper+slip", reference=True)
    assert np.max(np.abs(got - ref)) < 1e-12


def test_duty_is_the_setpoint_clamped_at_full_scale_and_encoders_count_the_wheels():
    robot = load_robot("pioneer3dx")
    plant = Eq12Plant(robot.motor_robot())
    assert plant.setpoint(0.5, 0.5) == pytest.approx((0.5 / 0.02 * 0.05, 0.0))
    assert plant.setpoint(3.0, 3.0) == plant.setpoint(1.0, 1.0)  # a duty beyond +-1 is the driver's +-1
    for _ in range(20):
        plant.advance(0.3, 0.5, TICK)
    st, cpr = plant.state, robot.counts_per_rev
    assert plant.encoder_counts() == (math.floor(st.wheel_angle_left / (2 * math.pi) * cpr),
                                      math.floor(st.wheel_angle_right / (2 * math.pi) * cpr))
    assert st.wheel_angle_right > st.wheel_angle_left > 0


def test_eq12_robot_file_rules(tmp_path):
    text = load_robot("khepera3").source and (
        "name = 'k'\n[geometry]\nwheel_radius = 0.05\ntrack = 0.3\na = 0.2\n[limits]\nu_max = 1.75\nw_max = 1.75\n"
        "[dynamics]\nalpha = [0.0228, 0.0568, -0.0001, 1.0030, 0.0732, 0.9981]\n")
    assert not parse_robot(text, "k.toml").emulatable  # no [wheel_loop]: simulated only
    loop = "[wheel_loop]\nkff = {kff}\nkp = {kp}\nkd = 0.0\nrate_hz = 10\n"
    robot = parse_robot(text + loop.format(kff=0.02, kp=0.0), "k.toml")
    assert robot.emulatable and robot.eq12_level and robot.firmware_problems() == []
    from wmrfil.robots.wheel_loop import eq12_loop_radii
    radii = eq12_loop_radii(robot.identified_alpha, robot.wheel_loop)  # type: ignore[arg-type]
    assert radii["translation"] == pytest.approx(math.exp(-0.1 * 1.0030 / 0.0228), abs=1e-9)
    assert radii["rotation"] == pytest.approx(math.exp(-0.1 * 0.9981 / 0.0568), abs=1e-9)
    # a proportional term the robot's fast own loop cannot take at 10 Hz: refused, one line
    unstable = parse_robot(text + loop.format(kff=0.02, kp=0.05), "k.toml")
    with pytest.raises(RobotFileError, match=r"around the identified eq.-12 robot is unstable \(spectral radius"):
        unstable.motor_robot()
    with pytest.raises(RobotFileError, match="kff must be > 0"):
        parse_robot(text + loop.format(kff=0.0, kp=0.0), "k.toml")
    with pytest.raises(InputError, match="payload"):
        Eq12Plant(robot.motor_robot(), parse_disturbance("payload"))


@pytest.mark.parametrize("robot", ["pioneer3dx", "khepera3"])
def test_sim_predicts_track_on_the_eq12_emulated_robot(robot):
    """The firmware (native) on the eq.-12-level robot, `track` against `sim --plant emulated`, the
    improved controller with the robot's own build (fil/controller_build.py) and the kinematic law."""
    from wmrfil.agreement import measure
    for controller in ("proposed", "kinematic"):
        a = measure("circle", controller, robot)
        print(a.row())
        assert a.iae_gap < 0.05 and a.final_gap_m < 0.005
