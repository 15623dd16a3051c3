"""Is a robot file's wheel loop safe to run on the firmware? Its gains inside what the firmware
accepts (protocol/wmr.toml's ranges) and its sampled loop stable on the robot's own motor and body.

The firmware's per-wheel loop (core/wheels.c) runs at rate_hz on the speed measured as the encoder
count difference over the last base period Ts (the mean wheel speed over that period), and holds
its duty d = kff t + kp e + kd (e[k] - e[k-1]) / Ts for the next period. Around the motor-level
plant (docs/emulator.md), linearised at rest, the two wheels' sum and difference are two
independent first-order modes J_i omega' = -c omega + g d, c = K_a K_b / R_a + B_e,
g = K_a V_s / R_a, with the inertia per wheel of the translation and of the rotation:

    J_translation = (m + 2 I_e / r^2) r^2 / 2
    J_rotation    = 2 r^2 (I_z + m b^2 + I_e d^2 / (2 r^2)) / d^2

Sampled exactly (zero-order hold, the measured speed the period's mean), each mode is a
third-order discrete system (the speed, its period mean, the previous mean for the derivative
term); the loop is stable when the spectral radius of its state matrix is below 1.
docs/emulator.md ("Is a wheel loop safe?") checks it against the emulator.
"""
from __future__ import annotations

import math

import numpy as np

from ..model import PhysicalParams, WheelLoopGains


def mode_time_constants(p: PhysicalParams) -> dict[str, float]:
    """tau = J / c [s] of the translation and the rotation mode (wheel speeds' sum and difference)."""
    m = p.motor
    c = m.torque_constant * m.back_emf_constant / m.armature_resistance + m.viscous_friction
    r, d = p.wheel_radius, p.track
    j_translation = (p.mass + 2 * m.rotor_gear_inertia / r ** 2) * r ** 2 / 2
    j_rotation = 2 * r ** 2 * (p.inertia + p.mass * p.com_offset ** 2 + m.rotor_gear_inertia * d ** 2 / (2 * r ** 2)) / d ** 2
    return {"translation": j_translation / c, "rotation": j_rotation / c}


def dc_gain(p: PhysicalParams) -> float:
    """Steady wheel speed per unit duty [rad/s] (the same for both modes): g / c."""
    m = p.motor
    c = m.torque_constant * m.back_emf_constant / m.armature_resistance + m.viscous_friction
    return m.torque_constant * m.supply_voltage / m.armature_resistance / c


def sampled_radius(tau: float, gain: float, kp: float, kd: float, ts: float) -> float:
    """Spectral radius of one mode's sampled loop (state: speed, its mean over the last period,
    the mean over the period before)."""
    a = math.exp(-ts / tau)
    mean_of_state = tau * (1 - a) / ts  # the period's mean speed: mean_of_state omega[k] + mean_of_duty d[k]
    to_state, mean_of_duty = (1 - a) * gain, gain * (1 - mean_of_state)
    k_d = kd / ts
    duty_row = np.array([0.0, -(kp + k_d), k_d])  # d[k] from (omega, mean[k], mean[k-1]); the targets drop out
    matrix = np.array([[a, 0.0, 0.0], [mean_of_state, 0.0, 0.0], [0.0, 1.0, 0.0]])
    matrix += np.outer([to_state, mean_of_duty, 0.0], duty_row)
    return float(max(abs(np.linalg.eigvals(matrix))))


def loop_radii(p: PhysicalParams, loop: WheelLoopGains) -> dict[str, float]:
    """The sampled wheel loop's spectral radius per mode on this robot (< 1: stable)."""
    gain = dc_gain(p)
    return {mode: sampled_radius(tau, gain, loop.kp, loop.kd, 1.0 / loop.rate_hz)
            for mode, tau in mode_time_constants(p).items()}


def firmware_envelope_problems(params: dict[str, float]) -> list[str]:
    """Every firmware parameter outside the range protocol/wmr.toml lets PARAM_SET accept."""
    from ..protocol import PARAMS_BY_NAME
    out = []
    for name, value in params.items():
        spec = PARAMS_BY_NAME[name]
        if not spec.min <= value <= spec.max:
            out.append(f"{name} = {value:g} is outside the firmware's range [{spec.min:g}, {spec.max:g}]")
    return out


def wheel_loop_problems(p: PhysicalParams, loop: WheelLoopGains) -> list[str]:
    """The modes in which the sampled loop is unstable, with their spectral radius."""
    unstable = [f"{rho:.2f} in {mode}" for mode, rho in loop_radii(p, loop).items() if rho >= 1.0]
    if not unstable:
        return []
    return [f"sampled at {loop.rate_hz:g} Hz its wheel loop (kp {loop.kp:g}, kd {loop.kd:g}) is unstable "
            f"(spectral radius {', '.join(unstable)})"]


def eq12_mode_time_constants(alpha: tuple[float, ...]) -> dict[str, float]:
    """An identified eq.-12 robot's two first-order modes at rest (alpha3, alpha5 terms vanish
    there): alpha1 u' = -alpha4 u + u_ref and alpha2 w' = -alpha6 w + w_ref, tau = alpha1 / alpha4
    and alpha2 / alpha6 [s]."""
    return {"translation": alpha[0] / alpha[3], "rotation": alpha[1] / alpha[5]}


def eq12_loop_radii(alpha: tuple[float, ...], loop: WheelLoopGains) -> dict[str, float]:
    """The firmware's sampled wheel loop around an eq.-12-level robot (fil/eq12_plant.py: the duty
    d is the setpoint d / kff of the robot's own loop): per mode the wheel speed (sum or half
    difference of the wheels) obeys tau omega' = -omega + d / (kff alpha_i), alpha4 or alpha6, the
    same first-order mode as the motor's, so the same sampled test applies."""
    out = {}
    for (mode, tau), steady in zip(eq12_mode_time_constants(alpha).items(), (alpha[3], alpha[5])):
        if not (tau > 0 and steady > 0):
            out[mode] = math.inf  # a mode that does not decay: unstable at any gain
            continue
        out[mode] = sampled_radius(tau, 1.0 / (loop.kff * steady), loop.kp, loop.kd, 1.0 / loop.rate_hz)
    return out


def eq12_wheel_loop_problems(alpha: tuple[float, ...], loop: WheelLoopGains) -> list[str]:
    unstable = [f"{rho:.2f} in {mode}" for mode, rho in eq12_loop_radii(alpha, loop).items() if rho >= 1.0]
    if not unstable:
        return []
    return [f"sampled at {loop.rate_hz:g} Hz its wheel loop (kp {loop.kp:g}, kd {loop.kd:g}) around the identified "
            f"eq.-12 robot is unstable (spectral radius {', '.join(unstable)})"]
