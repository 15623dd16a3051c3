"""Eq.-12-level plant: the emulated robot of a robot file that has only identified eq.-12
parameters (Martins' theta1..theta6 of the Pioneer 3-DX and Khepera III), no motor constants.

Such a robot is identified *with its own wheel-speed controller closed* (the Pioneer's onboard
PID takes velocity setpoints; Martins' eq. 12 is the response of that closed loop to them), so
there is no motor to emulate: the honest emulation is the identified closed loop itself. The
firmware's per-wheel loop on these robots is feed-forward only (robot file `[wheel_loop]`,
kp = kd = 0 by default), so each wheel's PWM duty is kff times its speed target and the plant reads
it back as the setpoint of the robot's own speed loop:

    omega_ref,i = d_i / kff                 d_i clamped to [-1, 1]: full scale 1 / kff rad/s
    u_ref = r (omega_ref,R + omega_ref,L) / 2,   w_ref = r (omega_ref,R - omega_ref,L) / d

and integrates eq. 12 (model.dynamic_derivative, Martins' signs) with (u_ref, w_ref) held for the
tick, with the simulator's uncertainty terms (disturbances.Disturbance.delta: the paper's
delta_x..delta_w, and slip as the simulator models it, on eq. 12's u and w rows). The wheels turn
at (u -+ w d / 2) / r and the encoders count them as on the motor-level plant (floor of the
angle x CPR / 2 pi, wrapping uint32). A firmware wheel loop with kp, kd > 0 would close a second
loop around the robot's own one; the plant reads its duty the same way, and the robot file check
(robots/wheel_loop.py) tests that loop's stability on eq. 12's two first-order modes.
docs/emulator.md ("Eq.-12-level robots"); tests/fil/test_eq12_plant.py holds it to scipy's
integration of eq. 12.

The state is kept as the motor-level plant's (MotorPlantState: axle centre, psi, u, w, wheel
angles), so the lockstep, the emulated robot and `sim --plant emulated` use either plant alike.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..disturbances import Disturbance
from ..errors import InputError
from ..model import RobotParams, dynamic_derivative
from .motor_plant import EncoderParams, MotorPlantState, RK4Plant
from .plant_kernels import EQ12_CONSTANTS, advance_eq12


@dataclass(frozen=True)
class Eq12RobotParams:
    """The emulated eq.-12 robot, filled from a robot file (`Robot.motor_robot()`)."""

    robot: RobotParams  # alpha, a, wheel radius, track (the robot file's)
    kff: float  # the firmware's feed-forward [duty per rad/s]: duty -> speed setpoint
    encoder: EncoderParams
    substep: float = 0.002  # integration step [s]

    def __post_init__(self) -> None:
        if not self.kff > 0:
            raise ValueError(f"an eq.-12-level robot needs wheel_loop.kff > 0 (the duty's full scale), got {self.kff}")

    @property
    def a(self) -> float:
        return self.robot.a


class Eq12Plant(RK4Plant):
    """One eq.-12 robot with MotorLevelPlant's interface: `advance(duty_left, duty_right, seconds)`,
    `encoder_counts()`, `point_h()`, `state`, `params.a`."""

    _kernel = staticmethod(advance_eq12)

    def __init__(self, params: Eq12RobotParams, disturbance: Disturbance | None = None,
                 start: MotorPlantState | None = None) -> None:
        self.params = params
        self.disturbance = disturbance or Disturbance()
        if self.disturbance.payload_kg:
            raise InputError(f"robot '{params.robot.name}' is an identified eq.-12 set (no [body]): a payload "
                             "cannot be added to it")
        self.state = start or MotorPlantState()
        rp, dist = params.robot, self.disturbance
        values = dict(zip(("a1", "a2", "a3", "a4", "a5", "a6"), rp.alpha), track=rp.track,
                      kinematic_amp=dist.kinematic_amp, lateral_slip_gain=dist.lateral_slip_gain,
                      dynamic_amp=dist.dynamic_amp, slip_ratio=dist.slip_ratio, wheel_radius=rp.wheel_radius)
        self._constants = np.array([values[k] for k in EQ12_CONSTANTS], dtype=float)
        self._compile_now()

    def setpoint(self, duty_left: float, duty_right: float) -> tuple[float, float]:
        """(u_ref, w_ref) the robot's own speed loop gets for these duties."""
        rp, kff = self.params.robot, self.params.kff
        om_l = min(1.0, max(-1.0, float(duty_left))) / kff
        om_r = min(1.0, max(-1.0, float(duty_right))) / kff
        return rp.wheel_radius * (om_r + om_l) / 2, rp.wheel_radius * (om_r - om_l) / rp.track

    _held = setpoint  # what the right-hand side holds over a tick

    def derivative(self, t: float, s: tuple[float, ...], u_ref: float, w_ref: float) -> tuple[float, ...]:
        """d/dt [x, y, psi, u, w, angle_l, angle_r] in plain Python from the simulator's own functions
        (model.dynamic_derivative for the point h, Disturbance.delta); plant_kernels._eq12_rates is the
        compiled copy."""
        x, y, psi, u, w, _, _ = s
        rp = self.params.robot
        h = np.array([x + rp.a * math.cos(psi), y + rp.a * math.sin(psi), psi, u, w])
        delta = self.disturbance.delta(t, h, rp)
        dh = dynamic_derivative(h, np.array([u_ref, w_ref]), np.asarray(rp.alpha), rp.a, delta)
        # the axle centre moves as h minus h's rotation about it
        dx = dh[0] + rp.a * w * math.sin(psi)
        dy = dh[1] - rp.a * w * math.cos(psi)
        half = rp.track / 2
        return (float(dx), float(dy), float(dh[2]), float(dh[3]), float(dh[4]),
                (u - w * half) / rp.wheel_radius, (u + w * half) / rp.wheel_radius)

    def wheel_speeds(self, u: float, w: float) -> tuple[float, float]:
        half = self.params.robot.track / 2
        r = self.params.robot.wheel_radius
        return (u - w * half) / r, (u + w * half) / r


def make_plant(params, disturbance: Disturbance | None = None, start: MotorPlantState | None = None):  # type: ignore[no-untyped-def]
    """The emulator's plant for a robot file's `motor_robot()` parameters: motor-level or eq.-12-level."""
    if isinstance(params, Eq12RobotParams):
        return Eq12Plant(params, disturbance, start)
    from .motor_plant import MotorLevelPlant
    return MotorLevelPlant(params, disturbance, start)
