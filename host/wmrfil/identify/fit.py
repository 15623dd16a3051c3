"""`host-tool identify fit`: eq. 12's six parameters from an identification log, by least squares.

Eq. 12's velocity rows are linear in alpha (Martins et al. identify theirs so):

    u_cmd = alpha1 u' + alpha4 u - alpha3 w^2        w_cmd = alpha2 w' + alpha6 w + alpha5 u w

A linear least-squares fit of these rows, with u' and w' from differences of the measured speeds,
starts an output-error least-squares fit (scipy.optimize.least_squares) that simulates the rows
under the logged commands and matches the wheel speeds as the firmware measured them (averaged
over its last base period, which the log's first line states); 95 % confidence intervals from
the Jacobian at the optimum. The last `holdout` fraction of the log is never fitted: the
coupled model runs free over it from the logged commands, and the normalised RMS error per
wheel (RMS error / standard deviation of the measured speed) says how well it predicts.
docs/identification.md.
"""
from __future__ import annotations


import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from scipy.optimize import least_squares

from ..errors import InputError
from ..robots import Robot, _resolve, parse_robot
from ..logs import LogError, read_log
from .excitation import CONTROL_PERIOD

if TYPE_CHECKING:
    from .motor_fit import MotorFit

MIN_SAMPLES = round(20.0 / CONTROL_PERIOD)  # 20 s of control steps
MIN_LEVEL_CHANGES = 10
SUBSTEPS = 10  # RK4 steps per control period in the output-error model
COLUMNS = ("t", "u_cmd", "w_cmd", "wheel_l", "wheel_r")
DUTY_COLUMNS = ("duty_left", "duty_right")  # optional: the emulated robot's log has them
Z95 = 1.959964


class IdentifyError(InputError):
    """A log the fit refuses (too short, gaps, time going backwards, too little excitation)."""


@dataclass(frozen=True)
class IdLog:
    t: np.ndarray
    command: np.ndarray  # (K, 2) u_cmd, w_cmd applied from t_k
    wheels: np.ndarray  # (K, 2) left, right wheel speed measured over the base period ending at t_k
    base_period: float
    source: str
    robot: str | None = None  # the robot the log's header names
    duties: np.ndarray | None = None  # (K, 2) left, right duty held from t_k, when the log has them


def read_identify_log(path: str | Path, min_samples: int = MIN_SAMPLES) -> IdLog:
    """A run log of the one schema (logs.read_log: identify run's, or any run's with the columns),
    its base period from the metadata (identify run writes it; else the control period)."""
    path = Path(path)
    try:
        run = read_log(path, "identification log")
    except LogError as exc:
        raise IdentifyError(str(exc)) from None
    missing = [c for c in COLUMNS if c not in run.names]
    if missing:
        raise IdentifyError(f"{path}: not an identification log: no column {missing[0]} "
                            f"(needs {', '.join(COLUMNS)}; write one with host-tool identify run)")
    try:
        base_period = float(run.meta.get("base_period_s", CONTROL_PERIOD))
    except ValueError:
        raise IdentifyError(f"{path}:1: base_period_s={run.meta['base_period_s']} is not a number") from None
    if not 0 < base_period <= CONTROL_PERIOD:
        raise IdentifyError(f"{path}:1: base_period_s={base_period:g} outside (0, {CONTROL_PERIOD:g}] s")
    robot = run.meta.get("robot")
    has_duties = all(c in run.names for c in DUTY_COLUMNS)
    a = np.column_stack([run[c] for c in COLUMNS + (DUTY_COLUMNS if has_duties else ())])
    if len(a) < min_samples:
        raise IdentifyError(f"{path}: too few samples: {len(a)} (at least {min_samples}, "
                            f"{min_samples * CONTROL_PERIOD:g} s at 10 Hz)")
    dt = np.diff(a[:, 0])
    if np.any(dt <= 0):
        k = int(np.argmax(dt <= 0)) + 1
        raise IdentifyError(f"{path}: time is not increasing at sample {k + 1} (t = {a[k, 0]:g} s after {a[k - 1, 0]:g} s)")
    gap = dt > 1.5 * CONTROL_PERIOD
    if np.any(gap):
        k = int(np.argmax(gap))
        raise IdentifyError(f"{path}: gap in the log: {dt[k]:.3g} s between t = {a[k, 0]:g} s and {a[k + 1, 0]:g} s "
                            f"(telemetry lost; every control period of {CONTROL_PERIOD:g} s is needed)")
    return IdLog(a[:, 0], a[:, 1:3], a[:, 3:5], base_period, str(path), robot, a[:, 5:7] if has_duties else None)


def check_excitation(log: IdLog) -> None:
    for j, (name, unit) in enumerate((("u_cmd", "m/s"), ("w_cmd", "rad/s"))):
        c = log.command[:, j]
        spread = float(np.std(c))
        changes = int(np.count_nonzero(np.abs(np.diff(c)) > 1e-6))
        if spread < 0.05 or changes < MIN_LEVEL_CHANGES:
            raise IdentifyError(f"{log.source}: too little excitation in {name}: standard deviation {spread:.3g} {unit}, "
                                f"{changes} level changes (needs >= 0.05 {unit} and >= {MIN_LEVEL_CHANGES}: "
                                "use host-tool identify run)")


def body_speeds(wheels: np.ndarray, r: float, d: float) -> np.ndarray:
    left, right = wheels[:, 0], wheels[:, 1]
    return np.stack([r * (right + left) / 2, r * (right - left) / d], axis=-1)


def wheel_speeds_of(body: np.ndarray, robot: Robot) -> np.ndarray:
    """(K, 2) left, right wheel speeds of (K, 2) body speeds (u, w): the inverse of body_speeds."""
    r, d = robot.wheel_radius, robot.track
    return np.stack([(body[:, 0] - body[:, 1] * d / 2) / r, (body[:, 0] + body[:, 1] * d / 2) / r], axis=-1)


def held_out_nrmse(predicted: np.ndarray, measured: np.ndarray) -> dict[str, float]:
    """RMS(predicted - measured) / std(measured), per wheel ((K, 2) left, right)."""
    return {name: float(np.sqrt(np.mean((predicted[:, j] - measured[:, j]) ** 2)) / max(float(np.std(measured[:, j])), 1e-12))
            for j, name in enumerate(("wheel_l", "wheel_r"))}


def simulate(alpha: np.ndarray, command: np.ndarray, start: tuple[float, float], base_period: float,
             cross: np.ndarray | None = None, row: int | None = None) -> np.ndarray:
    """(K, 2) measured (u, w) eq. 12 predicts: state from `start` at t_0, command k held over
    [t_k, t_k+1), each sample the mean over the base period ending at t_k. With `row` (0: u, 1: w)
    only that row is integrated and the other speed is taken from `cross` (the measured one)."""
    a1, a2, a3, a4, a5, a6 = (float(v) for v in alpha)
    h = CONTROL_PERIOD / SUBSTEPS
    window = max(1, int(round(base_period / h)))
    u, w = start
    n = len(command)
    out = np.empty((n, 2))
    out[0] = start
    for k in range(n - 1):
        ur, wr = float(command[k, 0]), float(command[k, 1])
        acc_u = acc_w = 0.0
        for i in range(SUBSTEPS):
            if row is not None:
                if cross is None:
                    raise RuntimeError("invariant broken: cross is None")
                f = (i + 0.5) / SUBSTEPS  # the other speed, interpolated between samples
                other = (1 - f) * cross[k, 1 - row] + f * cross[k + 1, 1 - row]
                if row == 0:
                    w = other
                else:
                    u = other

            def du(uu: float, ww: float) -> float:
                return (ur + a3 * ww * ww - a4 * uu) / a1

            def dw(uu: float, ww: float) -> float:
                return (wr - a5 * uu * ww - a6 * ww) / a2
            k1u, k1w = du(u, w), dw(u, w)
            k2u, k2w = du(u + h / 2 * k1u, w + h / 2 * k1w), dw(u + h / 2 * k1u, w + h / 2 * k1w)
            k3u, k3w = du(u + h / 2 * k2u, w + h / 2 * k2w), dw(u + h / 2 * k2u, w + h / 2 * k2w)
            k4u, k4w = du(u + h * k3u, w + h * k3w), dw(u + h * k3u, w + h * k3w)
            u_new = u + h / 6 * (k1u + 2 * k2u + 2 * k3u + k4u)
            w_new = w + h / 6 * (k1w + 2 * k2w + 2 * k3w + k4w)
            if i >= SUBSTEPS - window:  # trapezoid mean over the measurement window
                acc_u += (u + u_new) / 2
                acc_w += (w + w_new) / 2
            u, w = u_new, w_new
        out[k + 1] = (acc_u / window, acc_w / window)
    return out


def linear_estimate(y: np.ndarray, command: np.ndarray) -> np.ndarray:
    """Eq. 12's rows as linear regressions (derivatives by central differences)."""
    u, w = y[:, 0], y[:, 1]
    du = np.gradient(u, CONTROL_PERIOD)
    dw = np.gradient(w, CONTROL_PERIOD)
    # the command held over [t_k, t_k+1) drives the mean speed of the next sample: shift by one
    ur, wr = command[:-1, 0], command[:-1, 1]
    uu, ww, duu, dww = (u[1:] + u[:-1]) / 2, (w[1:] + w[:-1]) / 2, (du[1:] + du[:-1]) / 2, (dw[1:] + dw[:-1]) / 2
    th_u = np.linalg.lstsq(np.stack([duu, uu, -ww * ww], axis=-1), ur, rcond=None)[0]  # a1, a4, a3
    th_w = np.linalg.lstsq(np.stack([dww, ww, uu * ww], axis=-1), wr, rcond=None)[0]  # a2, a6, a5
    alpha = np.array([th_u[0], th_w[0], th_u[2], th_u[1], th_w[2], th_w[1]])
    alpha[0], alpha[1] = max(alpha[0], 1e-3), max(alpha[1], 1e-3)
    return alpha


@dataclass(frozen=True)
class FitResult:
    alpha: np.ndarray
    ci95: np.ndarray  # half widths
    nrmse: dict[str, float]  # held-out, per wheel
    fit_samples: int
    holdout_samples: int
    linear_alpha: np.ndarray
    motor: "MotorFit | None" = None  # the motor-level constants, when the log has duties
    motor_note: str = ""  # why they were not fitted

    def table(self, truth: tuple[float, ...] | None = None, motor_truth: tuple[float, float, float] | None = None) -> str:
        lines = ["parameter      estimate      95 % CI" + ("      robot file   error" if truth else "")]
        for i in range(6):
            line = f"alpha{i + 1}   {self.alpha[i]:12.5g}  +- {self.ci95[i]:9.2g}"
            if truth:
                rel = (self.alpha[i] - truth[i]) / truth[i] if truth[i] else math.nan
                line += f"   {truth[i]:12.5g}  {rel:+7.1%}"
            lines.append(line)
        lines.append(f"held-out validation ({self.holdout_samples} samples, the model running free from the logged "
                     "commands): NRMSE " + ", ".join(f"{k} {v:.2%}" for k, v in self.nrmse.items())
                     + f"; fitted on {self.fit_samples} samples")
        lines.append(self.motor.table(motor_truth) if self.motor is not None else self.motor_note)
        return "\n".join(lines)


def fit_log(log: IdLog, robot: Robot, holdout: float = 0.3) -> FitResult:
    check_excitation(log)
    y = body_speeds(log.wheels, robot.wheel_radius, robot.track)
    n_fit = int(round(len(y) * (1 - holdout)))
    yf, cf = y[:n_fit], log.command[:n_fit]
    start = linear_estimate(yf, cf)
    alpha = start.copy()
    ci = np.zeros(6)
    # each row on its own (the other speed as measured): three parameters each, well conditioned
    for row, (i_in, i_damp, i_cross) in enumerate(((0, 3, 2), (1, 5, 4))):
        idx = [i_in, i_damp, i_cross]

        def residual(th: np.ndarray) -> np.ndarray:
            a = alpha.copy()
            a[idx] = th
            return simulate(a, cf, tuple(yf[0]), log.base_period, cross=yf, row=row)[:, row] - yf[:, row]
        res = least_squares(residual, alpha[idx], x_scale=np.maximum(np.abs(alpha[idx]), 1e-3), method="lm")
        alpha[idx] = res.x
        dof = max(1, len(res.fun) - 3)
        s2 = float(res.fun @ res.fun) / dof
        try:
            cov = np.linalg.inv(res.jac.T @ res.jac) * s2
            ci[idx] = Z95 * np.sqrt(np.maximum(np.diag(cov), 0.0))
        except np.linalg.LinAlgError:
            ci[idx] = math.inf
    if not (alpha[0] > 0 and alpha[1] > 0):
        raise IdentifyError(f"{log.source}: the fit gave alpha1 = {alpha[0]:.3g}, alpha2 = {alpha[1]:.3g} (must be > 0): "
                            "the log does not excite the dynamics")
    # held-out: the coupled model runs free from the first held-out sample
    yv, cv = y[n_fit:], log.command[n_fit:]
    pred = simulate(alpha, cv, tuple(yv[0]), log.base_period)
    nrmse = held_out_nrmse(wheel_speeds_of(pred, robot), log.wheels[n_fit:])
    motor, note = None, ""
    if log.duties is None:
        note = "motor level: not fitted (the log has no duty_left, duty_right columns)"
    elif robot.physical is None:
        note = f"motor level: not fitted (the base robot '{robot.name}' has no [body] and [motor])"
    elif abs(log.base_period - CONTROL_PERIOD) > 1e-9:
        note = (f"motor level: not fitted (the wheel loop runs every {log.base_period:g} s and the log holds one duty "
                f"per {CONTROL_PERIOD:g} s period)")
    else:
        from .motor_fit import fit_motor
        motor = fit_motor(y, log.duties, robot, n_fit, log.base_period)
    return FitResult(alpha, ci, nrmse, n_fit, len(yv), start, motor, note)


def identified_robot_text(base: Robot, base_spec: str, result: FitResult, name: str, log_source: str) -> str:
    """The base robot file with the identified [dynamics] alpha (and a new name)."""
    text, _ = _resolve(base_spec)
    text = re.sub(r"(?ms)^\[dynamics\].*?(?=^\[|\Z)", "", text)
    text = re.sub(r'(?m)^(name|description|based_on) = ".*"\n', "", text)
    head = (f'# Identified by host-tool identify fit from {log_source} on the base robot {base.name}\n'
            f'name = "{name}"\ndescription = "{base.name} with eq. 12 alpha identified from {Path(log_source).name}"\n'
            f'based_on = "{base.name}"\n')
    if result.motor is not None:
        text = _with_identified_motor(text, result.motor)
    ci = ", ".join(f"{c:.3g}" for c in result.ci95)
    tail = (f"\n[dynamics]\n# 95 % confidence half widths: {ci}; held-out NRMSE "
            + ", ".join(f"{k} {v:.2%}" for k, v in result.nrmse.items())
            + "\nalpha = [" + ", ".join(f"{v:.6g}" for v in result.alpha) + "]\n")
    out = head + text.rstrip() + "\n" + tail
    parse_robot(out, "identified robot")  # what we write must load
    return out


def _with_identified_motor(text: str, motor: "MotorFit") -> str:
    """The base robot file's [motor] with the identified constants (R_a and V_s kept from the base)."""
    values = {"torque_constant": motor.torque_constant, "back_emf_constant": motor.torque_constant,
              "rotor_gear_inertia": float(motor.values[2])}
    note = ""
    if motor.viscous_friction >= 0:
        values["viscous_friction"] = motor.viscous_friction
    else:  # c below K_a K_b / R_a: within the noise of a nearly frictionless motor, or R_a is off
        note = f" (B_e = c - K_a K_b / R_a came out {motor.viscous_friction:.3g} < 0: the base's value kept)"
    section = re.search(r"(?ms)^\[motor\].*?(?=^\[|\Z)", text)
    if section is None:
        return text
    body = section.group(0)
    for key, value in values.items():
        body = re.sub(rf"(?m)^{key} = [^#\n]*(#.*)?$", f"{key} = {value:.6g}", body)
    ci = ", ".join(f"{c:.3g}" for c in motor.ci95)
    body = (f"# identified from the duties: g = {motor.values[0]:.5g} N m, c = {motor.values[1]:.5g} N m s/rad, "
            f"I_e = {motor.values[2]:.5g} kg m^2 (95 % half widths {ci}), K_a = K_b{note}\n") + body
    return text[:section.start()] + body + text[section.end():]
