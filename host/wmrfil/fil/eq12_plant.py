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
from numba import njit

from ..disturbances import Disturbance
from ..errors import InputError
from ..model import RobotParams, dynamic_derivative
from .motor_plant import EncoderParams, MotorPlantState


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


# constants of the right-hand side, in this order, as _advance_eq12 reads them
_CONSTANTS = ("a1", "a2", "a3", "a4", "a5", "a6", "track", "kinematic_amp", "lateral_slip_gain", "dynamic_amp",
              "slip_ratio", "wheel_radius")


@njit(cache=True, nogil=True, inline="always")
def _rates(t: float, psi: float, u: float, w: float, u_ref: float, w_ref: float, c: np.ndarray
           ) -> tuple[float, float, float, float, float, float, float]:
    """Eq12Plant.derivative, term by term (c: the _CONSTANTS values)."""
    a1, a2, a3, a4, a5, a6, d, kin_amp, lat_gain, dyn_amp, slip, r = (
        c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7], c[8], c[9], c[10], c[11])
    cs, sn = math.cos(psi), math.sin(psi)
    lateral = kin_amp * math.sin(t) + lat_gain * u * w
    du = (a3 / a1) * w * w - (a4 / a1) * u + u_ref / a1 + dyn_amp * (2 * math.sin(t) + math.cos(t))
    dw = -(a5 / a2) * u * w - (a6 / a2) * w + w_ref / a2 + dyn_amp * (2 * math.cos(t) - math.sin(t))
    half = d / 2
    if slip != 0.0:
        sl, sr = -slip * (u - w * half), -slip * (u + w * half)
        du += a4 / (2 * a1) * (sl + sr)
        dw += a6 / (a2 * d) * (sr - sl) - a5 / a2 * lateral
    return (u * cs - lateral * sn, u * sn + lateral * cs, w, du, dw, (u - w * half) / r, (u + w * half) / r)


@njit(cache=True, nogil=True)
def _advance_eq12(s: np.ndarray, t: float, u_ref: float, w_ref: float, h: float, n: int, c: np.ndarray) -> float:
    """n RK4 substeps of h on s = [x, y, psi, u, w, angle_l, angle_r] in place; returns the new time."""
    h2, h6 = h / 2, h / 6
    x, y, psi, u, w, al, ar = s[0], s[1], s[2], s[3], s[4], s[5], s[6]
    for _ in range(n):
        a1, b1, p1, u1, w1, l1, r1 = _rates(t, psi, u, w, u_ref, w_ref, c)
        a2, b2, p2, u2, w2, l2, r2 = _rates(t + h2, psi + h2 * p1, u + h2 * u1, w + h2 * w1, u_ref, w_ref, c)
        a3, b3, p3, u3, w3, l3, r3 = _rates(t + h2, psi + h2 * p2, u + h2 * u2, w + h2 * w2, u_ref, w_ref, c)
        a4, b4, p4, u4, w4, l4, r4 = _rates(t + h, psi + h * p3, u + h * u3, w + h * w3, u_ref, w_ref, c)
        x = x + h6 * (a1 + 2 * a2 + 2 * a3 + a4)
        y = y + h6 * (b1 + 2 * b2 + 2 * b3 + b4)
        psi = psi + h6 * (p1 + 2 * p2 + 2 * p3 + p4)
        u = u + h6 * (u1 + 2 * u2 + 2 * u3 + u4)
        w = w + h6 * (w1 + 2 * w2 + 2 * w3 + w4)
        al = al + h6 * (l1 + 2 * l2 + 2 * l3 + l4)
        ar = ar + h6 * (r1 + 2 * r2 + 2 * r3 + r4)
        t += h
    s[0], s[1], s[2], s[3], s[4], s[5], s[6] = x, y, psi, u, w, al, ar
    return t


class Eq12Plant:
    """One eq.-12 robot with MotorLevelPlant's interface: `advance(duty_left, duty_right, seconds)`,
    `encoder_counts()`, `point_h()`, `state`, `params.a`."""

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
        self._constants = np.array([values[k] for k in _CONSTANTS], dtype=float)
        _advance_eq12(np.zeros(7), 0.0, 0.0, 0.0, 0.0, 0, self._constants)  # compiled before the firmware starts

    def setpoint(self, duty_left: float, duty_right: float) -> tuple[float, float]:
        """(u_ref, w_ref) the robot's own speed loop gets for these duties."""
        rp, kff = self.params.robot, self.params.kff
        om_l = min(1.0, max(-1.0, float(duty_left))) / kff
        om_r = min(1.0, max(-1.0, float(duty_right))) / kff
        return rp.wheel_radius * (om_r + om_l) / 2, rp.wheel_radius * (om_r - om_l) / rp.track

    def derivative(self, t: float, s: tuple[float, ...], u_ref: float, w_ref: float) -> tuple[float, ...]:
        """d/dt [x, y, psi, u, w, angle_l, angle_r] in plain Python from the simulator's own functions
        (model.dynamic_derivative for the point h, Disturbance.delta); _rates is the compiled copy."""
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

    def advance(self, duty_left: float, duty_right: float, seconds: float) -> None:
        """Hold the duties (clamped to [-1, 1]) for `seconds`, integrating with RK4 substeps."""
        u_ref, w_ref = self.setpoint(duty_left, duty_right)
        n = max(1, int(math.ceil(seconds / self.params.substep - 1e-9)))
        st = self.state
        s = np.array([st.x_c, st.y_c, st.psi, st.u, st.w, st.wheel_angle_left, st.wheel_angle_right])
        t = _advance_eq12(s, st.t, u_ref, w_ref, seconds / n, n, self._constants)
        self.state = MotorPlantState(t, *s.tolist())

    def advance_reference(self, duty_left: float, duty_right: float, seconds: float) -> None:
        """`advance` in plain Python through `derivative` (what the compiled one is tested against)."""
        u_ref, w_ref = self.setpoint(duty_left, duty_right)
        n = max(1, int(math.ceil(seconds / self.params.substep - 1e-9)))
        h = seconds / n
        st = self.state
        s = (st.x_c, st.y_c, st.psi, st.u, st.w, st.wheel_angle_left, st.wheel_angle_right)
        t = st.t
        f = self.derivative
        for _ in range(n):
            k1 = f(t, s, u_ref, w_ref)
            k2 = f(t + h / 2, tuple(a + h / 2 * k for a, k in zip(s, k1)), u_ref, w_ref)
            k3 = f(t + h / 2, tuple(a + h / 2 * k for a, k in zip(s, k2)), u_ref, w_ref)
            k4 = f(t + h, tuple(a + h * k for a, k in zip(s, k3)), u_ref, w_ref)
            s = tuple(a + h / 6 * (q1 + 2 * q2 + 2 * q3 + q4) for a, q1, q2, q3, q4 in zip(s, k1, k2, k3, k4))
            t += h
        self.state = MotorPlantState(t, *s)

    def wheel_speeds(self, u: float, w: float) -> tuple[float, float]:
        half = self.params.robot.track / 2
        r = self.params.robot.wheel_radius
        return (u - w * half) / r, (u + w * half) / r

    def encoder_counts(self) -> tuple[int, int]:
        """Quadrature counter values (uint32, wrapping) of the left and right wheel."""
        cpr = self.params.encoder.counts_per_rev
        to_counts = lambda angle: int(math.floor(angle / (2 * math.pi) * cpr)) & 0xFFFFFFFF  # noqa: E731
        return to_counts(self.state.wheel_angle_left), to_counts(self.state.wheel_angle_right)

    def point_h(self) -> tuple[float, float]:
        st, a = self.state, self.params.a
        return st.x_c + a * math.cos(st.psi), st.y_c + a * math.sin(st.psi)


def make_plant(params, disturbance: Disturbance | None = None, start: MotorPlantState | None = None):  # type: ignore[no-untyped-def]
    """The emulator's plant for a robot file's `motor_robot()` parameters: motor-level or eq.-12-level."""
    if isinstance(params, Eq12RobotParams):
        return Eq12Plant(params, disturbance, start)
    from .motor_plant import MotorLevelPlant
    return MotorLevelPlant(params, disturbance, start)
