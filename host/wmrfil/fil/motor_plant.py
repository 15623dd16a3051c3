"""Motor-level plant: PWM duty -> motor voltage -> torque through the gearbox -> the robot's
dynamics (with the paper's slip terms and disturbances) -> wheel speeds -> encoder counts.

This is what the emulator hands the firmware instead of motors and encoders. Its velocity-level
behaviour is eq. 12: with the firmware's wheel PD loop closed around it, alpha follows from the
motor constants and the PD gains (`alpha_with_wheel_pd`, derived in docs/emulator.md).
`advance` runs the RK4 substeps in one compiled call (numba, `_advance_rk4`); `derivative` is
the same right-hand side in plain Python, the reference a test holds the compiled one to.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from ..disturbances import Disturbance
from ..model import PhysicalParams, WheelLoopGains, alpha_from_physical


@dataclass(frozen=True)
class EncoderParams:
    counts_per_rev: int = 1320  # JGB37-520 1:30: 11 pulses x 4 (quadrature) x 30

    def __post_init__(self) -> None:
        if self.counts_per_rev <= 0:
            raise ValueError(f"counts_per_rev must be > 0, got {self.counts_per_rev}")


# The firmware's wheel loop gains (duty per rad/s); the numbers come from the robot file.
WheelPdGains = WheelLoopGains


def _default_physical() -> PhysicalParams:
    from ..robots import load_robot
    physical = load_robot().physical
    if physical is None:
        raise RuntimeError("invariant broken: physical is None")
    return physical


@dataclass(frozen=True)
class MotorRobotParams:
    """The emulated robot: filled from a robot file (`Robot.motor_robot()`); default the default robot."""

    physical: PhysicalParams = field(default_factory=_default_physical)
    encoder: EncoderParams = field(default_factory=EncoderParams)
    a: float = 0.2  # point of interest, for reporting h
    substep: float = 0.002  # integration step [s]


def alpha_with_wheel_pd(p: PhysicalParams, pd: WheelLoopGains) -> tuple[float, ...]:
    """Eq. 12's alpha for this motor-level robot with a continuous wheel PD + feed-forward loop
    (model.alpha_from_physical; derived in docs/emulator.md)."""
    return tuple(float(v) for v in alpha_from_physical(p, pd))


@dataclass
class MotorPlantState:
    t: float = 0.0
    x_c: float = 0.0  # axle centre
    y_c: float = 0.0
    psi: float = 0.0
    u: float = 0.0
    w: float = 0.0
    wheel_angle_left: float = 0.0  # [rad]
    wheel_angle_right: float = 0.0


# constants of the right-hand side, in this order, as _advance_rk4 reads them
_CONSTANTS = ("wheel_radius", "track", "mass", "com_offset", "k_elec", "supply_voltage", "back_emf_constant",
              "viscous_friction", "mass_eff", "inertia_eff", "grip", "kinematic_amp", "lateral_slip_gain",
              "dynamic_amp")


@njit(cache=True, nogil=True, inline="always")
def _rates(t: float, psi: float, u: float, w: float, dl: float, dr: float, c: np.ndarray
           ) -> tuple[float, float, float, float, float, float, float]:
    """MotorLevelPlant.derivative, term by term in its order (c: the _CONSTANTS values)."""
    r, d, m, b, k_elec, vs, kb, be, mass_eff, inertia_eff, grip, kin_amp, lat_gain, dyn_amp = (
        c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7], c[8], c[9], c[10], c[11], c[12], c[13])
    half = d / 2
    om_l, om_r = (u - w * half) / r, (u + w * half) / r
    tau_l = k_elec * (vs * dl - kb * om_l) - be * om_l
    tau_r = k_elec * (vs * dr - kb * om_r) - be * om_r
    du = (m * b * w * w + (tau_r + tau_l) / r) / mass_eff
    dw = (-m * b * u * w + d / (2 * r) * (tau_r - tau_l)) / inertia_eff
    lateral = kin_amp * math.sin(t) + lat_gain * u * w
    cs, sn = math.cos(psi), math.sin(psi)
    du += dyn_amp * (2 * math.sin(t) + math.cos(t))
    dw += dyn_amp * (2 * math.cos(t) - math.sin(t))
    return grip * u * cs - lateral * sn, grip * u * sn + lateral * cs, grip * w, du, dw, om_l, om_r


@njit(cache=True, nogil=True)
def _advance_rk4(s: np.ndarray, t: float, dl: float, dr: float, h: float, n: int, c: np.ndarray) -> float:
    """n RK4 substeps of h on s = [x, y, psi, u, w, angle_l, angle_r] in place; returns the new time.
    Only psi, u, w enter the right-hand side, so the stages carry those three."""
    h2, h6 = h / 2, h / 6
    x, y, psi, u, w, al, ar = s[0], s[1], s[2], s[3], s[4], s[5], s[6]
    for _ in range(n):
        a1, b1, p1, u1, w1, l1, r1 = _rates(t, psi, u, w, dl, dr, c)
        a2, b2, p2, u2, w2, l2, r2 = _rates(t + h2, psi + h2 * p1, u + h2 * u1, w + h2 * w1, dl, dr, c)
        a3, b3, p3, u3, w3, l3, r3 = _rates(t + h2, psi + h2 * p2, u + h2 * u2, w + h2 * w2, dl, dr, c)
        a4, b4, p4, u4, w4, l4, r4 = _rates(t + h, psi + h * p3, u + h * u3, w + h * w3, dl, dr, c)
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


class MotorLevelPlant:
    """One robot. `advance(duty_left, duty_right, seconds)`; `encoder_counts()` as the timers read them."""

    def __init__(self, params: MotorRobotParams | None = None, disturbance: Disturbance | None = None,
                 start: MotorPlantState | None = None) -> None:
        self.params = params or MotorRobotParams()
        phys = self.params.physical
        if disturbance and disturbance.payload_kg:
            phys = phys.with_payload(disturbance.payload_kg)
        self.phys = phys
        self.disturbance = disturbance or Disturbance()
        self.state = start or MotorPlantState()
        mo = phys.motor
        r, d = phys.wheel_radius, phys.track
        self._mass_eff = phys.mass + 2 * mo.rotor_gear_inertia / r**2
        self._inertia_eff = phys.inertia + phys.mass * phys.com_offset**2 + mo.rotor_gear_inertia * d * d / (2 * r * r)
        dist = self.disturbance
        values = dict(wheel_radius=r, track=d, mass=phys.mass, com_offset=phys.com_offset,
                      k_elec=mo.torque_constant / mo.armature_resistance, supply_voltage=mo.supply_voltage,
                      back_emf_constant=mo.back_emf_constant, viscous_friction=mo.viscous_friction,
                      mass_eff=self._mass_eff, inertia_eff=self._inertia_eff, grip=1.0 - dist.slip_ratio,
                      kinematic_amp=dist.kinematic_amp, lateral_slip_gain=dist.lateral_slip_gain,
                      dynamic_amp=dist.dynamic_amp)
        self._constants = np.array([values[k] for k in _CONSTANTS], dtype=float)
        # Compile (or load from numba's cache) here, before the firmware starts: a first-call JIT
        # inside the first lockstep step stalls the samples for seconds while the wheels may turn,
        # and the firmware's HIL sample timeout (2 s of its clock) stops the run.
        _advance_rk4(np.zeros(7), 0.0, 0.0, 0.0, 0.0, 0, self._constants)

    # -- physics -------------------------------------------------------------------------------
    def wheel_speeds(self, u: float, w: float) -> tuple[float, float]:
        half = self.phys.track / 2
        r = self.phys.wheel_radius
        return (u - w * half) / r, (u + w * half) / r

    def derivative(self, t: float, s: tuple[float, ...], duty_l: float, duty_r: float) -> tuple[float, ...]:
        """d/dt [x, y, psi, u, w, angle_l, angle_r] (plain Python; _rates is the compiled copy)."""
        x, y, psi, u, w, _, _ = s
        p, mo, dist = self.phys, self.phys.motor, self.disturbance
        r, d, m, b = p.wheel_radius, p.track, p.mass, p.com_offset
        om_l, om_r = self.wheel_speeds(u, w)
        k_elec = mo.torque_constant / mo.armature_resistance
        tau_l = k_elec * (mo.supply_voltage * duty_l - mo.back_emf_constant * om_l) - mo.viscous_friction * om_l
        tau_r = k_elec * (mo.supply_voltage * duty_r - mo.back_emf_constant * om_r) - mo.viscous_friction * om_r
        du = (m * b * w * w + (tau_r + tau_l) / r) / self._mass_eff
        dw = (-m * b * u * w + d / (2 * r) * (tau_r - tau_l)) / self._inertia_eff
        # ground motion: longitudinal slip lets the ground speed fall behind the wheels' speed;
        # the paper's delta_x, delta_y (lateral slip, eq. 14-15) and delta_v, delta_w act as in eq. 12
        grip = 1.0 - dist.slip_ratio
        lateral = dist.kinematic_amp * math.sin(t) + dist.lateral_slip_gain * u * w
        c, sn = math.cos(psi), math.sin(psi)
        du += dist.dynamic_amp * (2 * math.sin(t) + math.cos(t))
        dw += dist.dynamic_amp * (2 * math.cos(t) - math.sin(t))
        return (grip * u * c - lateral * sn, grip * u * sn + lateral * c, grip * w, du, dw, om_l, om_r)

    def advance(self, duty_left: float, duty_right: float, seconds: float) -> None:
        """Hold the duties (clamped to [-1, 1]) for `seconds`, integrating with RK4 substeps."""
        dl = min(1.0, max(-1.0, float(duty_left)))
        dr = min(1.0, max(-1.0, float(duty_right)))
        n = max(1, int(math.ceil(seconds / self.params.substep - 1e-9)))
        st = self.state
        s = np.array([st.x_c, st.y_c, st.psi, st.u, st.w, st.wheel_angle_left, st.wheel_angle_right])
        t = _advance_rk4(s, st.t, dl, dr, seconds / n, n, self._constants)
        self.state = MotorPlantState(t, *s.tolist())

    def advance_reference(self, duty_left: float, duty_right: float, seconds: float) -> None:
        """`advance` in plain Python through `derivative` (what the compiled one is tested against)."""
        dl = min(1.0, max(-1.0, float(duty_left)))
        dr = min(1.0, max(-1.0, float(duty_right)))
        n = max(1, int(math.ceil(seconds / self.params.substep - 1e-9)))
        h = seconds / n
        st = self.state
        s = (st.x_c, st.y_c, st.psi, st.u, st.w, st.wheel_angle_left, st.wheel_angle_right)
        t = st.t
        f = self.derivative
        for _ in range(n):
            k1 = f(t, s, dl, dr)
            k2 = f(t + h / 2, tuple(a + h / 2 * k for a, k in zip(s, k1)), dl, dr)
            k3 = f(t + h / 2, tuple(a + h / 2 * k for a, k in zip(s, k2)), dl, dr)
            k4 = f(t + h, tuple(a + h * k for a, k in zip(s, k3)), dl, dr)
            s = tuple(a + h / 6 * (q1 + 2 * q2 + 2 * q3 + q4) for a, q1, q2, q3, q4 in zip(s, k1, k2, k3, k4))
            t += h
        self.state = MotorPlantState(t, *s)

    # -- what sensors see -----------------------------------------------------------------------
    def encoder_counts(self) -> tuple[int, int]:
        """Quadrature counter values (uint32, wrapping) of the left and right wheel."""
        cpr = self.params.encoder.counts_per_rev
        to_counts = lambda angle: int(math.floor(angle / (2 * math.pi) * cpr)) & 0xFFFFFFFF  # noqa: E731
        return to_counts(self.state.wheel_angle_left), to_counts(self.state.wheel_angle_right)

    def point_h(self) -> tuple[float, float]:
        st, a = self.state, self.params.a
        return st.x_c + a * math.cos(st.psi), st.y_c + a * math.sin(st.psi)
