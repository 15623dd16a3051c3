import math
from dataclasses import replace

import numpy as np
import pytest

from wmrfil.disturbances import Disturbance
from wmrfil.fil.motor_plant import MotorLevelPlant, MotorRobotParams, WheelPdGains, alpha_with_wheel_pd
from wmrfil.model import alpha_eq13
from wmrfil.robots import load_robot


def table2():
    physical = load_robot("table2").physical
    assert physical is not None
    return physical


def table2_loop(kp: float, kd: float, kff: float) -> WheelPdGains:
    """table2's wheel loop (its rate) with other gains."""
    loop = load_robot("table2").wheel_loop
    assert loop is not None
    return replace(loop, kp=kp, kd=kd, kff=kff)


def table2_plant(disturbance: Disturbance | None = None) -> MotorLevelPlant:
    return MotorLevelPlant(load_robot("table2").motor_robot(), disturbance)


def test_without_feed_forward_the_wheel_pd_alpha_is_eq13():
    # a per-wheel loop acts on w like eq. 13's rotational loop with K_PR = K_PT d / 2, K_DR = K_DT d / 2
    p = table2()
    r, d, vs = p.wheel_radius, p.track, p.motor.supply_voltage
    pd = table2_loop(kp=0.2, kd=0.03, kff=0.0)
    k_pt, k_dt = pd.kp * vs / r, pd.kd * vs / r
    eq13 = alpha_eq13(p, k_pt, k_dt, k_pt * d / 2, k_dt * d / 2)
    assert np.allclose(alpha_with_wheel_pd(p, pd), eq13, rtol=1e-12)


def test_feed_forward_cancelling_back_emf_brings_alpha4_near_one():
    p = table2()
    a_ff = alpha_with_wheel_pd(p, table2_loop(kp=0.2, kd=0.0, kff=p.motor.back_emf_constant / p.motor.supply_voltage))
    a_no = alpha_with_wheel_pd(p, table2_loop(kp=0.2, kd=0.0, kff=0.0))
    assert 1 < a_ff[3] < 1.05 < a_no[3]


def test_motor_plant_matches_eq12_alpha_with_a_continuous_pd():
    # close the PD around the motor plant at 1 kHz (nearly continuous) and compare the steady
    # state and the first-order rise of u with eq. 12 (alpha from alpha_with_wheel_pd)
    plant = table2_plant()
    pd = table2_loop(kp=0.2, kd=0.0, kff=0.025)
    alpha = alpha_with_wheel_pd(plant.phys, pd)
    u_cmd, dt = 0.1, 0.001  # small enough that the duty never saturates
    target = u_cmd / plant.phys.wheel_radius
    for _ in range(int(0.05 / dt)):
        om_l, om_r = plant.wheel_speeds(plant.state.u, plant.state.w)
        plant.advance(pd.kff * target + pd.kp * (target - om_l), pd.kff * target + pd.kp * (target - om_r), dt)
    tau = alpha[0] / alpha[3]
    expected = u_cmd / alpha[3] * (1 - math.exp(-0.05 / tau))
    assert plant.state.u == pytest.approx(expected, rel=0.02)
    for _ in range(int(2.0 / dt)):
        om_l, om_r = plant.wheel_speeds(plant.state.u, plant.state.w)
        plant.advance(pd.kff * target + pd.kp * (target - om_l), pd.kff * target + pd.kp * (target - om_r), dt)
    assert plant.state.u == pytest.approx(u_cmd / alpha[3], rel=1e-3)
    assert abs(plant.state.w) < 1e-9


def test_encoders_count_wheel_revolutions_and_wrap():
    plant = table2_plant()
    plant.advance(0.5, 0.5, 2.0)
    left, right = plant.encoder_counts()
    revs = plant.state.wheel_angle_left / (2 * math.pi)
    assert left == right == math.floor(revs * 1320)
    plant.state.wheel_angle_left = -2 * math.pi / 1320 * 0.5  # half a count backwards
    assert plant.encoder_counts()[0] == 0xFFFFFFFF


def test_full_reverse_duty_drives_backwards_and_duty_is_clamped():
    plant = table2_plant()
    plant.advance(-5.0, -5.0, 3.0)  # clamped to -1
    mo = plant.phys.motor
    k = mo.torque_constant / mo.armature_resistance
    no_load = mo.supply_voltage * k / (k * mo.back_emf_constant + mo.viscous_friction) * plant.phys.wheel_radius
    assert plant.state.u == pytest.approx(-no_load, rel=0.01)  # 3 s = 11 mechanical time constants


def test_payload_and_slip_slow_the_robot():
    base, loaded = table2_plant(), table2_plant(disturbance=Disturbance(payload_kg=2.0, slip_ratio=0.2))
    for p in (base, loaded):
        p.advance(0.3, 0.3, 0.3)
    assert loaded.state.u < base.state.u and loaded.state.x_c < 0.8 * base.state.x_c


def test_bad_encoder_resolution():
    from wmrfil.fil.motor_plant import EncoderParams
    with pytest.raises(ValueError, match="counts_per_rev"):
        EncoderParams(counts_per_rev=0)


def test_compiled_advance_equals_the_python_reference():
    """The compiled RK4 (numba) and the plain-Python derivative give the same states, bit for bit."""
    import numpy as np
    from wmrfil.disturbances import parse_disturbance
    rng = np.random.default_rng(5)
    for dist in ("none", "paper+slip", "sand"):
        fast = table2_plant(disturbance=parse_disturbance(dist))
        slow = table2_plant(disturbance=parse_disturbance(dist))
        for _ in range(40):
            dl, dr = rng.uniform(-1.2, 1.2, 2)
            seconds = float(rng.choice([0.1, 0.01, 0.0537]))
            fast.advance(dl, dr, seconds)
            slow.advance_reference(dl, dr, seconds)
            assert fast.state == slow.state
            assert fast.encoder_counts() == slow.encoder_counts()
        assert abs(fast.state.x_c) + abs(fast.state.psi) > 0.01  # it moved


def test_the_compiled_plant_is_ready_before_the_first_step():
    # A first-call JIT inside the first lockstep step stalled the samples for seconds and tripped
    # the firmware's 2 s HIL sample timeout (the wheel test's twin track, on a loaded machine).
    import subprocess
    import sys
    code = ("from wmrfil.fil import motor_plant as m, plant_kernels as k\n"
            "from wmrfil.robots import load_robot\n"
            "m.MotorLevelPlant(load_robot('table2').motor_robot())\n"
            "print(len(k.advance_motor.signatures))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=120)
    assert out.stdout.strip() == "1"
