from dataclasses import replace

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from wmrfil.disturbances import Disturbance
from wmrfil.model import (PSI, U, W, X_H, Y_H, MotorParams, PhysicalParams, PlantKind, RobotParams, alpha_eq13,
                          dynamic_derivative, robot_by_name)
from wmrfil.robots import load_robot
from wmrfil.sim import Plant, SimConfig
from wmrfil.trajectories import Line


def advance(robot: RobotParams, state, command, seconds: float, plant=PlantKind.DYNAMIC, disturbance=Disturbance()):
    config = SimConfig(Line(), robot, plant=plant, disturbance=disturbance)
    p = Plant(config)
    s = np.array(state, dtype=float)[None, :]
    cmd = np.array(command, dtype=float)[None, :]
    for k in range(int(round(seconds / 0.1))):
        s = p.advance(s, cmd, k * 0.1, 0.1)
    return s[0]


@pytest.mark.parametrize("plant", [PlantKind.KINEMATIC, PlantKind.DYNAMIC])
def test_rest_stays_at_rest(plant):
    s = advance(robot_by_name("table2"), [0.3, -0.2, 0.5, 0, 0], [0, 0], 5.0, plant)
    assert np.allclose(s, [0.3, -0.2, 0.5, 0, 0], atol=1e-12)


def test_constant_u_gives_a_straight_line_at_u_ref_over_alpha4():
    robot = robot_by_name("table2")
    psi0 = 0.7
    s = advance(robot, [0, 0, psi0, 0, 0], [0.5, 0], 10.0)
    assert s[PSI] == pytest.approx(psi0, abs=1e-12)
    assert s[W] == pytest.approx(0, abs=1e-12)
    assert np.arctan2(s[Y_H], s[X_H]) == pytest.approx(psi0, abs=1e-9)  # on the ray from the start
    assert s[U] == pytest.approx(0.5 / robot.alpha[3], rel=1e-6)  # steady state of eq. 12's u row


def test_kinematic_plant_follows_command_exactly():
    robot = robot_by_name("table2")
    s = advance(robot, [0, 0, 0, 0, 0], [0.4, 0.0], 2.0, PlantKind.KINEMATIC)
    assert s[X_H] == pytest.approx(0.8, abs=1e-12) and s[Y_H] == pytest.approx(0, abs=1e-12)
    # a constant turn: the axle centre runs on a circle of radius u / w; h sits a ahead of it
    s = advance(robot, [robot.a, 0, 0, 0, 0], [0.5, 2 * np.pi / 10], 10.0, PlantKind.KINEMATIC)
    assert s[X_H] == pytest.approx(robot.a, abs=1e-6) and s[Y_H] == pytest.approx(0, abs=1e-6)


def test_eq13_on_hand_computed_numbers():
    # round numbers: R_a/K_a = 2, K_a K_b / R_a + B_e = 1 + 0 -> terms are easy to do by hand
    motor = MotorParams(armature_resistance=2.0, torque_constant=1.0, back_emf_constant=2.0, viscous_friction=0.0,
                        rotor_gear_inertia=0.01, supply_voltage=12.0)
    p = PhysicalParams(mass=4.0, inertia=0.1, wheel_radius=0.1, tire_radius=0.1, track=0.5, com_offset=0.05, motor=motor)
    a = alpha_eq13(p, k_pt=10.0, k_dt=1.0, k_pr=20.0, k_dr=2.0)
    # a1 = (2 (4*0.1*0.1 + 0.02) + 2*0.1*1) / (2*0.1*10) = (0.12 + 0.2) / 2
    assert a[0] == pytest.approx(0.16)
    # a2 = (2 (0.01*0.25 + 2*0.1*0.1*(0.1 + 4*0.0025)) + 2*0.1*0.5*2) / (2*0.1*0.5*20) = (0.0094 + 0.2) / 2
    assert a[1] == pytest.approx(0.1047)
    assert a[2] == pytest.approx(2 * 4 * 0.05 * 0.1 / (2 * 10))  # 0.002
    assert a[3] == pytest.approx(2 * 1.0 / (0.1 * 10) + 1)  # 3
    assert a[4] == pytest.approx(2 * 4 * 0.05 * 0.1 / (0.5 * 20))  # 0.004
    assert a[5] == pytest.approx(2 * 1.0 * 0.5 / (2 * 0.1 * 20) + 1)  # 1.25


def test_payload_raises_the_inertia_terms():
    robot = load_robot("table2")
    light, heavy = robot.alpha(), robot.alpha(0.4)
    assert heavy[0] > light[0] and heavy[1] > light[1] and heavy[2] > light[2]


def test_rk4_plant_agrees_with_scipy_solve_ivp_under_disturbance():
    robot = robot_by_name("pioneer3dx")
    dist = Disturbance(kinematic_amp=1.5, dynamic_amp=1.0, slip_ratio=0.1, lateral_slip_gain=0.05)
    x0, cmd = np.array([0, 0, 0.3, 0.2, 0.1]), np.array([0.6, 0.8])

    def f(t, s):
        return dynamic_derivative(s, cmd, np.asarray(robot.alpha), robot.a, dist.delta(t, s, robot))

    ref = solve_ivp(f, (0, 3.0), x0, rtol=1e-10, atol=1e-12).y[:, -1]
    ours = advance(robot, x0, cmd, 3.0, disturbance=dist)
    assert np.allclose(ours, ref, atol=1e-6)


def test_bad_parameters_are_refused():
    table2 = load_robot("table2").params()
    with pytest.raises(ValueError, match="alpha"):
        replace(table2, alpha=(0.1, 0.2, 0, 1, 0))
    with pytest.raises(ValueError, match="point of interest"):
        replace(table2, alpha=(0.1, 0.2, 0, 1, 0, 1), a=0.0)
    with pytest.raises(ValueError, match="payload"):
        load_robot("table2").physical.with_payload(-1)
    with pytest.raises(ValueError, match="unknown robot"):
        robot_by_name("tank")
