import math

import numpy as np
import pytest

from wmrfil.metrics import control_effort, integral_errors, step_response


def test_integral_errors_hand_computed():
    iae, ise, mae = integral_errors(np.array([1.0, -2.0, 0.5, 0.0]), dt=0.1)
    assert iae == pytest.approx(0.35)  # (1 + 2 + 0.5 + 0) * 0.1
    assert ise == pytest.approx(0.525)  # (1 + 4 + 0.25) * 0.1
    assert mae == pytest.approx(0.875)  # 3.5 / 4


def test_control_effort_hand_computed():
    cmds = np.array([[1.0, -0.5], [0.0, 2.0], [-1.0, 0.0]])
    assert control_effort(cmds, 0.1) == pytest.approx(0.45)


def test_step_response_first_order_has_no_overshoot():
    t = np.arange(0, 30, 0.1)
    y = 1 - np.exp(-(t - 10) / 2.0)
    y[t < 10] = 0
    r = step_response(t, y, 10.0, 30.0, 0.0, 1.0)
    assert r.overshoot_pct == 0.0 and not r.oscillates
    # within 2 % once exp(-t/2) <= 0.02: t >= 2 ln 50 = 7.82 s, first sample after that 7.9 s
    assert r.settling_time_s == pytest.approx(7.9, abs=0.11)


def test_step_response_damped_oscillation():
    t = np.arange(0, 60, 0.05)
    zeta, wn = 0.2, 1.0
    wd = wn * math.sqrt(1 - zeta**2)
    tau = np.clip(t - 5, 0, None)
    y = 2 - 2 * np.exp(-zeta * wn * tau) * (np.cos(wd * tau) + zeta / math.sqrt(1 - zeta**2) * np.sin(wd * tau))
    y = 1 - y  # a step from 1 down to -1 (size -2), like the paper's second step
    r = step_response(t, y, 5.0, 60.0, 1.0, -1.0)
    expected = 100 * math.exp(-zeta * math.pi / math.sqrt(1 - zeta**2))  # 52.7 %
    assert r.overshoot_pct == pytest.approx(expected, rel=0.01)
    assert r.oscillates
    assert 15 < r.settling_time_s < 25  # 4 / (zeta wn) = 20 s envelope


def test_step_that_never_settles_reports_inf():
    t = np.arange(0, 10, 0.1)
    r = step_response(t, np.zeros_like(t), 0.0, 10.0, 0.0, 1.0)
    assert math.isinf(r.settling_time_s)
