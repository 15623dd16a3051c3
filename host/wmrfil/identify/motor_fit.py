"""The motor-level constants from the duties an identification log carries (`identify fit`).

With the duties d_L, d_R the firmware held over each logged period, the body of the base robot
(m, I_z, b, r, d: weighed and measured) and the driver's supply voltage V_s, the emulator's
motor-level model (docs/emulator.md) is

    (m + 2 I_e / r^2) u' = m b w^2 + (2 g d_sum - 2 c u / r) / r
    (I_z + m b^2 + I_e d^2 / (2 r^2)) w' = -m b u w + (d / r) (g d_diff - c w d / (2 r))

with d_sum = (d_R + d_L) / 2, d_diff = (d_R - d_L) / 2 and three motor constants at the wheel:
the torque per unit duty g = K_a V_s / R_a [N m], the viscous damping c = K_a K_b / R_a + B_e
[N m s/rad] (back-EMF and friction together) and the rotor and gear inertia I_e [kg m^2]. They
are what speeds and duties determine: K_a, K_b, R_a and B_e separately need a current or a stall
measurement (scaling K_a, K_b and R_a together changes neither g nor c once B_e compensates).
With R_a from the base robot file (an ohmmeter reading) and K_a = K_b (SI units, an ideal DC
motor) they give K_a = g R_a / V_s and B_e = c - K_a K_b / R_a.

Divided through, both rows are eq. 12's shape with the duties as inputs, so the fit reuses the
alpha fit's output-error simulator (fit.simulate): each row integrated under the held duties
with the other speed as measured, matched to the wheel speeds as the firmware measured them,
least squares in (g, c, I_e) jointly; 95 % intervals from the Jacobian; held-out NRMSE of the
coupled model running free from the duties. docs/identification.md.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from ..robots import Robot
from .excitation import CONTROL_PERIOD

NAMES = ("duty_torque", "damping", "rotor_gear_inertia")
UNITS = ("N m", "N m s/rad", "kg m^2")
Z95 = 1.959964


@dataclass(frozen=True)
class MotorFit:
    values: np.ndarray  # g, c, I_e
    ci95: np.ndarray  # half widths
    nrmse: dict[str, float]  # held-out, per wheel
    torque_constant: float  # K_a = K_b, with R_a of the base robot
    viscous_friction: float  # B_e = c - K_a K_b / R_a
    armature_resistance: float  # R_a taken from the base robot

    def table(self, truth: tuple[float, float, float] | None = None) -> str:
        lines = ["motor level, from the logged duties (the base robot's body and V_s):",
                 "parameter                 estimate      95 % CI" + ("      robot file   error" if truth else "")]
        for i, (name, unit) in enumerate(zip(NAMES, UNITS)):
            line = f"{name:18s} [{unit:9s}] {self.values[i]:11.5g}  +- {self.ci95[i]:9.2g}"
            if truth:
                line += f"   {truth[i]:12.5g}  {(self.values[i] - truth[i]) / truth[i]:+7.1%}"
            lines.append(line)
        lines.append(f"with R_a = {self.armature_resistance:g} ohm (base robot) and K_a = K_b: torque_constant = "
                     f"back_emf_constant = {self.torque_constant:.4g}, viscous_friction = {self.viscous_friction:.3g}")
        lines.append("held-out validation (the motor model running free from the logged duties): NRMSE "
                     + ", ".join(f"{k} {v:.2%}" for k, v in self.nrmse.items()))
        return "\n".join(lines)


def truth_of(robot: Robot) -> tuple[float, float, float]:
    """(g, c, I_e) of a physical robot file: what the fit should find on its emulated robot."""
    if robot.physical is None:
        raise RuntimeError("invariant broken: robot.physical is None")
    m = robot.physical.motor
    g = m.torque_constant * m.supply_voltage / m.armature_resistance
    c = m.torque_constant * m.back_emf_constant / m.armature_resistance + m.viscous_friction
    return g, c, m.rotor_gear_inertia


def duty_alpha(theta: np.ndarray, robot: Robot) -> np.ndarray:
    """Eq. 12's alpha for the rows divided by the duty gain: inputs d_sum (u row) and d_diff (w row)."""
    if robot.physical is None:
        raise RuntimeError("invariant broken: robot.physical is None")
    p = robot.physical
    g, c, inertia = (float(v) for v in theta)
    m, r, d = p.mass, p.wheel_radius, p.track
    m_e = m + 2 * inertia / r ** 2
    j_e = p.inertia + m * p.com_offset ** 2 + inertia * d ** 2 / (2 * r ** 2)
    return np.array([m_e * r / (2 * g), r * j_e / (d * g), m * p.com_offset * r / (2 * g), c / (g * r),
                     m * p.com_offset * r / (d * g), d * c / (2 * r * g)])


def duty_inputs(duties: np.ndarray) -> np.ndarray:
    """(K, 2) d_sum, d_diff from (K, 2) left, right duties."""
    return np.stack([(duties[:, 1] + duties[:, 0]) / 2, (duties[:, 1] - duties[:, 0]) / 2], axis=-1)


def start_estimate(y: np.ndarray, inputs: np.ndarray, robot: Robot) -> np.ndarray:
    """(g, c, I_e) from the rows as linear regressions on central differences: u' = A w^2 + B d_sum - C u,
    w' = -D u w + E d_diff - F w; then B = 2 g / (r M_e) and E = d g / (r J_e) fix g and I_e."""
    if robot.physical is None:
        raise RuntimeError("invariant broken: robot.physical is None")
    p = robot.physical
    r, d, m = p.wheel_radius, p.track, p.mass
    u, w = y[:, 0], y[:, 1]
    du, dw = np.gradient(u, CONTROL_PERIOD), np.gradient(w, CONTROL_PERIOD)
    mid = lambda v: (v[1:] + v[:-1]) / 2  # noqa: E731  # the input held over [t_k, t_k+1) drives the next mean
    ds, dd = inputs[:-1, 0], inputs[:-1, 1]
    uu, ww = mid(u), mid(w)
    b, _, c_u = np.linalg.lstsq(np.stack([ds, ww * ww, -uu], axis=-1), mid(du), rcond=None)[0]
    e, _, _ = np.linalg.lstsq(np.stack([dd, -uu * ww, -ww], axis=-1), mid(dw), rcond=None)[0]
    # 1/B = (m r / 2) / g + (1 / r) I_e / g and 1/E = (r (I_z + m b^2) / d) / g + (d / (2 r)) I_e / g
    lhs = np.array([[m * r / 2, 1 / r], [r * (p.inertia + m * p.com_offset ** 2) / d, d / (2 * r)]])
    inv_g, ie_over_g = np.linalg.solve(lhs, [1 / b, 1 / e])
    g = 1 / inv_g if inv_g > 0 else 1.0
    inertia = max(ie_over_g * g, 1e-6)
    m_e = m + 2 * inertia / r ** 2
    return np.array([g, max(c_u * r ** 2 * m_e / 2, 1e-6), inertia])


def fit_motor(y: np.ndarray, duties: np.ndarray, robot: Robot, n_fit: int, base_period: float) -> MotorFit:
    """The fit on y[:n_fit] (body speeds (u, w) as measured), validated on the rest."""
    from .fit import held_out_nrmse, simulate, wheel_speeds_of
    if robot.physical is None:
        raise RuntimeError("invariant broken: robot.physical is None")
    inputs = duty_inputs(duties)
    yf, inf = y[:n_fit], inputs[:n_fit]
    start = start_estimate(yf, inf, robot)

    def residual(log_theta: np.ndarray) -> np.ndarray:
        a = duty_alpha(np.exp(log_theta), robot)
        return np.concatenate([simulate(a, inf, tuple(yf[0]), base_period, cross=yf, row=row)[:, row] - yf[:, row]
                               for row in (0, 1)])
    res = least_squares(residual, np.log(start), method="lm")
    theta = np.exp(res.x)
    dof = max(1, len(res.fun) - 3)
    s2 = float(res.fun @ res.fun) / dof
    try:  # the Jacobian is in log(theta): d theta = theta d log(theta)
        cov_log = np.linalg.inv(res.jac.T @ res.jac) * s2
        ci = Z95 * theta * np.sqrt(np.maximum(np.diag(cov_log), 0.0))
    except np.linalg.LinAlgError:
        ci = np.full(3, math.inf)
    yv, iv = y[n_fit:], inputs[n_fit:]
    pred = wheel_speeds_of(simulate(duty_alpha(theta, robot), iv, tuple(yv[0]), base_period), robot)
    nrmse = held_out_nrmse(pred, wheel_speeds_of(yv, robot))
    motor = robot.physical.motor
    k = float(theta[0]) * motor.armature_resistance / motor.supply_voltage
    return MotorFit(theta, ci, nrmse, k, float(theta[1]) - k * k / motor.armature_resistance,
                    motor.armature_resistance)
