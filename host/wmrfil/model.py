"""Robot parameters and the plant: the kinematic unicycle (eq. 4) and the dynamic model (eq. 12-13).

State vector (last axis, batched over any leading axes): [x_h, y_h, psi, u, w]
    x_h, y_h  position of the point of interest h, a metres ahead of the axle centre [m]
    psi       heading [rad]
    u, w      forward and angular velocity [m/s, rad/s]
Inputs: the velocity references (u_ref, w_ref) sent to the robot's own wheel speed loops.
See docs/model.md for the derivation and every reading of the paper.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace
from enum import Enum

import numpy as np

from .errors import InputError

STATE_SIZE = 5
X, Y, PSI, U, W = range(STATE_SIZE)


class PlantKind(str, Enum):
    KINEMATIC = "kinematic"
    DYNAMIC = "dynamic"


@dataclass(frozen=True)
class MotorParams:
    """DC gear motor and its speed loop, values at the wheel shaft (after the 30:1 gearbox).

    Chosen for a 12 V gear motor whose no-load wheel speed (12 V / k_b = 40 rad/s, 2.0 m/s on a
    5 cm wheel) just covers table 2's 1.75 m/s; see docs/model.md.
    """

    armature_resistance: float = 5.0  # R_a [ohm]
    torque_constant: float = 0.30  # K_a [N m / A]
    back_emf_constant: float = 0.30  # K_b [V s / rad]
    viscous_friction: float = 0.005  # B_e [N m s / rad]
    rotor_gear_inertia: float = 0.001  # I_e, reflected to the wheel [kg m^2]
    kp_linear: float = 50.0  # K_PT (K_PL in the paper) [V s / m]
    kd_linear: float = 5.0  # K_DT [V s^2 / m]
    kp_angular: float = 50.0  # K_PR
    kd_angular: float = 5.0  # K_DR
    supply_voltage: float = 12.0  # [V]


@dataclass(frozen=True)
class PhysicalParams:
    """The paper's table 2 robot plus what eq. 13 also needs."""

    mass: float = 3.0  # m [kg]
    inertia: float = 0.006  # I_z about the vertical axis through the axle centre [kg m^2]
    wheel_radius: float = 0.05  # r [m]
    tire_radius: float = 0.05  # R_t, nominal tyre radius [m]
    track: float = 0.30  # d, wheel to wheel [m]
    com_offset: float = 0.02  # b, centre of mass ahead of the axle centre [m]
    motor: MotorParams = field(default_factory=MotorParams)

    def with_payload(self, payload_kg: float) -> "PhysicalParams":
        """The robot with a point payload over the axle centre (the paper's 400 g test)."""
        if payload_kg < 0:
            raise ValueError(f"payload must be >= 0 kg, got {payload_kg}")
        return replace(self, mass=self.mass + payload_kg)


def alpha_from_physical(p: PhysicalParams) -> np.ndarray:
    """Eq. 13 (De La Cruz & Carelli 2008): the six dynamic parameters from physical ones.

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
    a1 = (ra_ka * (m * rt * r + 2 * mo.rotor_gear_inertia) + 2 * r * mo.kd_linear) / (2 * r * mo.kp_linear)
    a2 = (
        ra_ka * (mo.rotor_gear_inertia * d**2 + 2 * rt * r * (p.inertia + m * b**2)) + 2 * r * d * mo.kd_angular
    ) / (2 * r * d * mo.kp_angular)
    a3 = ra_ka * m * b * rt / (2 * mo.kp_linear)
    a4 = back_emf_and_friction / (r * mo.kp_linear) + 1
    a5 = ra_ka * m * b * rt / (d * mo.kp_angular)
    a6 = back_emf_and_friction * d / (2 * r * mo.kp_angular) + 1
    return np.array([a1, a2, a3, a4, a5, a6])


# Identified sets from Martins' Simulink library (MathWorks File Exchange 44850), th1..th6.
LITERATURE_ALPHA: dict[str, tuple[float, ...]] = {
    "pioneer3dx": (0.2604, 0.2509, -0.000499, 0.9965, 0.00263, 1.0768),
    "pioneer3dx-nolaser": (0.5338, 0.2168, -0.0134, 0.9560, -0.0843, 1.0590),
    "pioneer3dx-laut2011": (0.2183, 0.1918, -0.0050, 0.9993, -0.0279, 1.0142),
    "khepera3": (0.0228, 0.0568, -0.0001, 1.0030, 0.0732, 0.9981),
}


@dataclass(frozen=True)
class Limits:
    """Command bounds (table 2: 1.75 m/s, 1.75 rad/s); accelerations inf = unlimited."""

    u_max: float = 1.75
    w_max: float = 1.75
    du_max: float = float("inf")
    dw_max: float = float("inf")

    def __post_init__(self) -> None:
        for name in ("u_max", "w_max", "du_max", "dw_max"):
            if not getattr(self, name) > 0:
                raise ValueError(f"limit {name} must be > 0, got {getattr(self, name)}")


@dataclass(frozen=True)
class RobotParams:
    """Everything the plant needs: dynamic parameters alpha (eq. 12), geometry, limits."""

    alpha: tuple[float, float, float, float, float, float]
    a: float = 0.2  # point of interest ahead of the axle centre [m]
    wheel_radius: float = 0.05
    track: float = 0.30
    limits: Limits = field(default_factory=Limits)
    name: str = "custom"

    def __post_init__(self) -> None:
        if len(self.alpha) != 6:
            raise ValueError(f"alpha needs 6 values, got {len(self.alpha)}")
        if self.alpha[0] <= 0 or self.alpha[1] <= 0:
            raise ValueError("alpha_1 and alpha_2 (inertia terms) must be > 0")
        if self.a <= 0:
            raise ValueError(f"point of interest distance a must be > 0 (eq. 41 divides by it), got {self.a}")

    @staticmethod
    def from_physical(p: PhysicalParams | None = None, a: float = 0.2, limits: Limits | None = None,
                      name: str = "table2") -> "RobotParams":
        p = p or PhysicalParams()
        return RobotParams(alpha=tuple(float(v) for v in alpha_from_physical(p)), a=a,  # type: ignore[arg-type]
                           wheel_radius=p.wheel_radius, track=p.track, limits=limits or Limits(), name=name)

    @staticmethod
    def literature(name: str, a: float = 0.2, limits: Limits | None = None) -> "RobotParams":
        if name not in LITERATURE_ALPHA:
            raise InputError(f"unknown robot '{name}' (known: {', '.join(ROBOT_NAMES)})")
        return RobotParams(alpha=LITERATURE_ALPHA[name], a=a, limits=limits or Limits(), name=name)


ROBOT_NAMES = ("table2", *LITERATURE_ALPHA)


def robot_by_name(name: str, payload_kg: float = 0.0) -> RobotParams:
    """The robot presets: 'table2' (eq. 13 from the paper's table 2) or a literature set."""
    if name == "table2":
        return RobotParams.from_physical(PhysicalParams().with_payload(payload_kg),
                                         name="table2" if payload_kg == 0 else f"table2+{payload_kg:g}kg")
    if payload_kg:
        raise ValueError("a payload can only be added to the physical 'table2' robot")
    return RobotParams.literature(name)


def dynamic_derivative(state: np.ndarray, command: np.ndarray, alpha: np.ndarray, a: float,
                       delta: np.ndarray | None = None) -> np.ndarray:
    """Eq. 12: d/dt [x_h, y_h, psi, u, w] for inputs command = [..., (u_ref, w_ref)].

    delta = [..., (delta_x, delta_y, delta_v, delta_w)] are the uncertainty terms of eq. 12.
    The signs of the u' and w' rows follow Martins et al. (references.md), which the paper's eq. 12
    reproduces except for the sign of the alpha_5 term.
    """
    psi, u, w = state[..., PSI], state[..., U], state[..., W]
    c, s = np.cos(psi), np.sin(psi)
    a1, a2, a3, a4, a5, a6 = alpha
    out = np.empty_like(state)
    out[..., X] = u * c - a * w * s
    out[..., Y] = u * s + a * w * c
    out[..., PSI] = w
    out[..., U] = (a3 / a1) * w * w - (a4 / a1) * u + command[..., 0] / a1
    out[..., W] = -(a5 / a2) * u * w - (a6 / a2) * w + command[..., 1] / a2
    if delta is not None:
        out[..., X] += delta[..., 0]
        out[..., Y] += delta[..., 1]
        out[..., U] += delta[..., 2]
        out[..., W] += delta[..., 3]
    return out


def kinematic_derivative(state: np.ndarray, a: float, delta: np.ndarray | None = None) -> np.ndarray:
    """Eq. 4 for the point h: the velocities u, w in the state are the commanded ones."""
    psi, u, w = state[..., PSI], state[..., U], state[..., W]
    c, s = np.cos(psi), np.sin(psi)
    out = np.zeros_like(state)
    out[..., X] = u * c - a * w * s
    out[..., Y] = u * s + a * w * c
    out[..., PSI] = w
    if delta is not None:
        out[..., X] += delta[..., 0]
        out[..., Y] += delta[..., 1]
    return out


def wrap_angle(angle: np.ndarray | float) -> np.ndarray:
    """Wrap to (-pi, pi]."""
    return np.pi - np.mod(np.pi - np.asarray(angle), 2 * np.pi)
