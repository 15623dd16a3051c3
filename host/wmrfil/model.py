"""Robot parameters and the plant: the kinematic unicycle (eq. 4) and the dynamic model (eq. 12-13).

State vector (last axis, batched over any leading axes): [x_h, y_h, psi, u, w]
    x_h, y_h  position of the point of interest h, a metres ahead of the axle centre [m]
    psi       heading [rad]
    u, w      forward and angular velocity [m/s, rad/s]
Inputs: the velocity commands (u_cmd, w_cmd; the paper's u_r, w_r) sent to the robot's own wheel speed loops.
See docs/model.md for the derivation and every reading of the paper.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from enum import Enum

import numpy as np


STATE_SIZE = 5
X_H, Y_H, PSI, U, W = range(STATE_SIZE)


class PlantKind(str, Enum):
    KINEMATIC = "kinematic"
    DYNAMIC = "dynamic"
    EMULATED = "emulated"  # the emulator's motor-level robot with the firmware's wheel loop (emulated_plant.py)


@dataclass(frozen=True)
class MotorParams:
    """DC gear motor and its driver, values at the wheel shaft (gearbox included). No defaults:
    the numbers live in the robot files (host/wmrfil/robots/*.toml)."""

    armature_resistance: float  # R_a [ohm]
    torque_constant: float  # K_a [N m / A]
    back_emf_constant: float  # K_b [V s / rad]
    viscous_friction: float  # B_e [N m s / rad]
    rotor_gear_inertia: float  # I_e, reflected to the wheel [kg m^2]
    supply_voltage: float  # V_s, the driver's full-duty voltage [V]


@dataclass(frozen=True)
class PhysicalParams:
    """The body (the paper's table 2 quantities) and its motors: what eq. 13 needs."""

    mass: float  # m [kg]
    inertia: float  # I_z about the vertical axis through the axle centre [kg m^2]
    wheel_radius: float  # r [m]
    tire_radius: float  # R_t, nominal tyre radius [m]
    track: float  # d, wheel to wheel [m]
    com_offset: float  # b, centre of mass ahead of the axle centre [m]
    motor: MotorParams

    def with_payload(self, payload_kg: float) -> "PhysicalParams":
        """The robot with a point payload over the axle centre (the paper's 400 g test)."""
        if payload_kg < 0:
            raise ValueError(f"payload must be >= 0 kg, got {payload_kg}")
        return replace(self, mass=self.mass + payload_kg)


@dataclass(frozen=True)
class WheelLoopGains:
    """The firmware's per-wheel speed loop (docs/conventions.md), duty per rad/s of wheel speed:
    duty = kff target + kp (target - measured) + kd d(error)/dt, run at rate_hz. No defaults: the
    robot file's [wheel_loop]."""

    kp: float
    kd: float
    kff: float
    rate_hz: float


def alpha_eq13(p: PhysicalParams, k_pt: float, k_dt: float, k_pr: float, k_dr: float) -> np.ndarray:
    """Eq. 13 (De La Cruz & Carelli 2008) literally: the six dynamic parameters from physical ones and
    the continuous speed-loop gains K_PT, K_DT (linear) and K_PR, K_DR (angular).

    Two corrections to the paper's typesetting, both restoring De La Cruz & Carelli's original and
    dimensional consistency: alpha_2's first term is divided by K_a, and alpha_4 does not carry
    the factor m b R_t (docs/model.md).
    """
    m, r, rt, d, b = p.mass, p.wheel_radius, p.tire_radius, p.track, p.com_offset
    mo = p.motor
    ra_ka = mo.armature_resistance / mo.torque_constant
    back_emf_and_friction = ra_ka * (
        mo.torque_constant * mo.back_emf_constant / mo.armature_resistance + mo.viscous_friction
    )
    a1 = (ra_ka * (m * rt * r + 2 * mo.rotor_gear_inertia) + 2 * r * k_dt) / (2 * r * k_pt)
    a2 = (ra_ka * (mo.rotor_gear_inertia * d**2 + 2 * rt * r * (p.inertia + m * b**2)) + 2 * r * d * k_dr) / (
        2 * r * d * k_pr)
    a3 = ra_ka * m * b * rt / (2 * k_pt)
    a4 = back_emf_and_friction / (r * k_pt) + 1
    a5 = ra_ka * m * b * rt / (d * k_pr)
    a6 = back_emf_and_friction * d / (2 * r * k_pr) + 1
    return np.array([a1, a2, a3, a4, a5, a6])


def alpha_from_physical(p: PhysicalParams, loop: WheelLoopGains) -> np.ndarray:
    """Eq. 12's alpha for a robot whose per-wheel loop is `loop`: eq. 13 generalised to a
    feed-forward kff (docs/model.md, docs/emulator.md). kff = 0 and kp = r K_PT / V_s give eq. 13
    back with K_PR = K_PT d / 2, K_DR = K_DT d / 2 (tests/fil/test_motor_plant.py, to 1e-12).
    alpha3..alpha6 (steady state) hold at any loop rate; alpha1, alpha2 are the continuous loop's."""
    m, r, d, b = p.mass, p.wheel_radius, p.track, p.com_offset
    mo = p.motor
    vs, ka, kb, ra, be, ie = (mo.supply_voltage, mo.torque_constant, mo.back_emf_constant, mo.armature_resistance,
                              mo.viscous_friction, mo.rotor_gear_inertia)
    gain = 2 * ka * vs * (loop.kff + loop.kp) / (ra * r * r)  # force per (m/s) of u_cmd, normalises to 1
    damping = 2 * ka * vs * loop.kp / (ra * r * r) + 2 * (ka * kb / ra + be) / (r * r)
    a1 = (m + 2 * ie / r**2 + 2 * ka * vs * loop.kd / (ra * r * r)) / gain
    a3 = m * b / gain
    a4 = damping / gain
    # rotation: the same loop acting on the wheel speed difference, torque arm d/2
    rot_gain = gain * d * d / 4
    a2 = (p.inertia + m * b * b + ie * d * d / (2 * r * r) + 2 * ka * vs * loop.kd / (ra * r * r) * d * d / 4) / rot_gain
    a5 = m * b / rot_gain
    a6 = damping * d * d / 4 / rot_gain
    return np.array([a1, a2, a3, a4, a5, a6])


@dataclass(frozen=True)
class Limits:
    """Command bounds; accelerations inf = unlimited. No speed defaults: a robot's limits are its
    robot file's ([limits], host/wmrfil/robots/*.toml; `load_robot(NAME).limits`)."""

    u_max: float
    w_max: float
    du_max: float = float("inf")
    dw_max: float = float("inf")

    def __post_init__(self) -> None:
        for name in ("u_max", "w_max", "du_max", "dw_max"):
            if not getattr(self, name) > 0:
                raise ValueError(f"limit {name} must be > 0, got {getattr(self, name)}")


@dataclass(frozen=True)
class RobotParams:
    """Everything the plant needs: dynamic parameters alpha (eq. 12), geometry, limits. No geometry
    or limit defaults: they are a robot file's (`load_robot(NAME).params()`, `robot_by_name`)."""

    alpha: tuple[float, float, float, float, float, float]
    a: float  # point of interest ahead of the axle centre [m]
    wheel_radius: float  # r [m]
    track: float  # d, wheel to wheel [m]
    limits: Limits
    name: str = "custom"

    def __post_init__(self) -> None:
        if len(self.alpha) != 6:
            raise ValueError(f"alpha needs 6 values, got {len(self.alpha)}")
        if self.alpha[0] <= 0 or self.alpha[1] <= 0:
            raise ValueError("alpha_1 and alpha_2 (inertia terms) must be > 0")
        if self.a <= 0:
            raise ValueError(f"point of interest distance a must be > 0 (eq. 41 divides by it), got {self.a}")



def robot_by_name(name: str, payload_kg: float = 0.0) -> RobotParams:
    """The simulator's view of a robot file: a built-in name (host/wmrfil/robots/) or a TOML path."""
    from .robots import load_robot
    return load_robot(name).params(payload_kg)


def dynamic_derivative(state: np.ndarray, command: np.ndarray, alpha: np.ndarray, a: float,
                       delta: np.ndarray | None = None) -> np.ndarray:
    """Eq. 12: d/dt [x_h, y_h, psi, u, w] for inputs command = [..., (u_cmd, w_cmd)].

    delta = [..., (delta_x, delta_y, delta_v, delta_w)] are the uncertainty terms of eq. 12.
    The signs of the u' and w' rows follow Martins et al. (references.md), which the paper's eq. 12
    reproduces except for the sign of the alpha_5 term.
    """
    psi, u, w = state[..., PSI], state[..., U], state[..., W]
    c, s = np.cos(psi), np.sin(psi)
    a1, a2, a3, a4, a5, a6 = alpha
    out = np.empty_like(state)
    out[..., X_H] = u * c - a * w * s
    out[..., Y_H] = u * s + a * w * c
    out[..., PSI] = w
    out[..., U] = (a3 / a1) * w * w - (a4 / a1) * u + command[..., 0] / a1
    out[..., W] = -(a5 / a2) * u * w - (a6 / a2) * w + command[..., 1] / a2
    if delta is not None:
        out[..., X_H] += delta[..., 0]
        out[..., Y_H] += delta[..., 1]
        out[..., U] += delta[..., 2]
        out[..., W] += delta[..., 3]
    return out


def kinematic_derivative(state: np.ndarray, a: float, delta: np.ndarray | None = None) -> np.ndarray:
    """Eq. 4 for the point h: the velocities u, w in the state are the commanded ones."""
    psi, u, w = state[..., PSI], state[..., U], state[..., W]
    c, s = np.cos(psi), np.sin(psi)
    out = np.zeros_like(state)
    out[..., X_H] = u * c - a * w * s
    out[..., Y_H] = u * s + a * w * c
    out[..., PSI] = w
    if delta is not None:
        out[..., X_H] += delta[..., 0]
        out[..., Y_H] += delta[..., 1]
    return out


def wrap_angle(angle: np.ndarray | float) -> np.ndarray:
    """Wrap to (-pi, pi]."""
    return np.pi - np.mod(np.pi - np.asarray(angle), 2 * np.pi)
