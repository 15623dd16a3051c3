"""Motor-level plant: PWM duty -> motor voltage -> torque through the gearbox -> the robot's
dynamics (with the paper's slip terms and disturbances) -> wheel speeds -> encoder counts.

This is what the emulator hands the firmware instead of motors and encoders. Its velocity-level
behaviour is eq. 12: with the firmware's wheel PD loop closed around it, alpha follows from the
motor constants and the PD gains (`alpha_with_wheel_pd`, derived in docs/emulator.md).
`advance` runs the RK4 substeps in one compiled call (numba, fil/plant_kernels.py, the integrator
both emulator plants use); `derivative` is the same right-hand side in plain Python, the reference
a test holds the compiled one to.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from ..disturbances import Disturbance
from ..model import PhysicalParams, WheelLoopGains, alpha_from_physical
from .plant_kernels import MOTOR_CONSTANTS, advance_motor, rk4_reference


@dataclass(frozen=True)
class EncoderParams:
    counts_per_rev: int  # the robot file's [encoder] (no default)

    def __post_init__(self) -> None:
        if self.counts_per_rev <= 0:
            raise ValueError(f"counts_per_rev must be > 0, got {self.counts_per_rev}")


# The firmware's wheel loop gains (duty per rad/s); the numbers come from the robot file.
WheelPdGains = WheelLoopGains


@dataclass(frozen=True)
class MotorRobotParams:
    """The emulated robot, filled from a robot file (`load_robot(NAME).motor_robot()`): no robot
    defaults, the body, motors, encoder and a are that file's."""

    physical: PhysicalParams
    encoder: EncoderParams
    a: float  # point of interest, for reporting h [m]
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


class RK4Plant:
    """What both emulator plants (MotorLevelPlant, eq12_plant.Eq12Plant) share: the state, `advance`
    by RK4 substeps in one compiled call (fil/plant_kernels.py) and its plain-Python reference, and
    what the sensors see. A plant sets `state`, `params` (`substep`, `encoder`, `a`), `_constants`
    and `_kernel`, and says what its right-hand side holds over a tick (`_held`) and what it is
    (`derivative`)."""

    params: Any  # MotorRobotParams or eq12_plant.Eq12RobotParams: substep, encoder, a
    state: MotorPlantState
    _constants: np.ndarray
    _kernel: Callable[..., tuple[float, ...]]  # a plant_kernels entry point: (t, *s, p, q, h, n, c) -> (t, *s)

    def _held(self, duty_left: float, duty_right: float) -> tuple[float, float]:
        """The two inputs of the right-hand side, held for a tick with these duties."""
        raise NotImplementedError

    def derivative(self, t: float, s: tuple[float, ...], p: float, q: float) -> tuple[float, ...]:
        """d/dt [x, y, psi, u, w, angle_l, angle_r] in plain Python (the compiled rates' reference)."""
        raise NotImplementedError

    def _compile_now(self) -> None:
        # Compile (or load from numba's cache) here, before the firmware starts: a first-call JIT
        # inside the first lockstep step stalls the samples for seconds while the wheels may turn,
        # and the firmware's HIL sample timeout (2 s of its clock) stops the run. Then no second
        # signature: a state set by hand with an int in it converts to this one, not a new JIT.
        self._kernel(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0, self._constants)
        self._kernel.disable_compile()  # type: ignore[attr-defined]

    def advance(self, duty_left: float, duty_right: float, seconds: float) -> None:
        """Hold the duties (clamped to [-1, 1]) for `seconds`, integrating with RK4 substeps."""
        p, q = self._held(duty_left, duty_right)
        n = max(1, int(math.ceil(seconds / self.params.substep - 1e-9)))
        st = self.state
        self.state = MotorPlantState(*self._kernel(st.t, st.x_c, st.y_c, st.psi, st.u, st.w, st.wheel_angle_left,
                                                   st.wheel_angle_right, p, q, seconds / n, n, self._constants))

    def advance_reference(self, duty_left: float, duty_right: float, seconds: float) -> None:
        """`advance` in plain Python through `derivative` (what the compiled one is tested against)."""
        p, q = self._held(duty_left, duty_right)
        n = max(1, int(math.ceil(seconds / self.params.substep - 1e-9)))
        st = self.state
        s = (st.x_c, st.y_c, st.psi, st.u, st.w, st.wheel_angle_left, st.wheel_angle_right)
        t, s = rk4_reference(self.derivative, st.t, s, p, q, seconds / n, n)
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


class MotorLevelPlant(RK4Plant):
    """One robot. `advance(duty_left, duty_right, seconds)`; `encoder_counts()` as the timers read them."""

    _kernel = staticmethod(advance_motor)

    def __init__(self, params: MotorRobotParams, disturbance: Disturbance | None = None,
                 start: MotorPlantState | None = None) -> None:
        self.params = params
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
        self._constants = np.array([values[k] for k in MOTOR_CONSTANTS], dtype=float)
        self._compile_now()

    # -- physics -------------------------------------------------------------------------------
    def wheel_speeds(self, u: float, w: float) -> tuple[float, float]:
        half = self.phys.track / 2
        r = self.phys.wheel_radius
        return (u - w * half) / r, (u + w * half) / r

    def derivative(self, t: float, s: tuple[float, ...], duty_l: float, duty_r: float) -> tuple[float, ...]:
        """d/dt [x, y, psi, u, w, angle_l, angle_r] (plain Python; plant_kernels._motor_rates is the compiled copy)."""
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

    def _held(self, duty_left: float, duty_right: float) -> tuple[float, float]:
        return min(1.0, max(-1.0, float(duty_left))), min(1.0, max(-1.0, float(duty_right)))
