"""Tracking metrics (paper eq. 42-43, table 3-4); docs/metrics.md defines each one exactly.

The error is the distance d_e = |(x_ref - x_h, y_ref - y_h)| of section IV.D, sampled at the control
instants t_k = k Ts; integrals are rectangle sums over those samples.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np

SETTLING_BAND = 0.02  # settled once within 2 % of the step size for good


@dataclass(frozen=True)
class StepResponse:
    """The response of y_h to one step change of the reference."""

    at_s: float
    overshoot_pct: float
    settling_time_s: float  # inf: never settled before the next change
    oscillates: bool


@dataclass(frozen=True)
class TrackingMetrics:
    iae: float
    ise: float
    mae: float
    control_effort: float
    final_error_m: float
    max_error_m: float
    steps: list[StepResponse] = field(default_factory=list)

    def as_dict(self) -> dict[str, object]:
        d: dict[str, object] = {k: v for k, v in asdict(self).items() if k != "steps"}
        if self.steps:
            d["overshoot_pct"] = [s.overshoot_pct for s in self.steps]
            # JSON has no infinity: a step that never settles is null
            d["settling_time_s"] = [s.settling_time_s if np.isfinite(s.settling_time_s) else None for s in self.steps]
            d["oscillates"] = [s.oscillates for s in self.steps]
            d["step_times_s"] = [s.at_s for s in self.steps]
        return d


def integral_errors(error: np.ndarray, dt: float) -> tuple[float, float, float]:
    """IAE = sum |e| dt, ISE = sum e^2 dt, MAE = mean |e| over the samples."""
    e = np.abs(np.asarray(error, dtype=float))
    return float(e.sum() * dt), float((e * e).sum() * dt), float(e.mean())


def control_effort(commands: np.ndarray, dt: float) -> float:
    """Total control effort: sum over samples of (|u_cmd| [m/s] + |w_cmd| [rad/s]) dt."""
    return float(np.abs(np.asarray(commands)).sum() * dt)


def step_response(t: np.ndarray, y: np.ndarray, t_step: float, t_end: float, before: float,
                  after: float) -> StepResponse:
    """Overshoot, settling time and oscillation of y after a step from `before` to `after` at t_step.

    Overshoot: the largest excursion beyond the new level, in % of the step size. Settling time:
    from t_step until |y - after| stays within 2 % of the step size up to t_end. Oscillates: y
    crosses the 2 % band around the new level from one side to the other at least twice.
    """
    size = after - before
    if size == 0:
        raise ValueError("a step response needs a non-zero step")
    mask = (t >= t_step) & (t < t_end)
    ts, ys = t[mask], y[mask]
    dev = (ys - after) * np.sign(size)  # > 0: beyond the new level
    overshoot = max(0.0, float(dev.max()) / abs(size) * 100.0) if len(dev) else 0.0
    band = SETTLING_BAND * abs(size)
    outside = np.abs(ys - after) > band
    if not outside.any():
        settling = 0.0
    elif outside[-1]:
        settling = float("inf")
    else:
        last_out = int(np.nonzero(outside)[0][-1])
        settling = float(ts[last_out + 1] - t_step)
    side = np.sign(ys - after)[outside]
    crossings = int(np.count_nonzero(np.diff(side) != 0)) if len(side) > 1 else 0
    return StepResponse(float(t_step), overshoot, settling, crossings >= 2)


def tracking_metrics(t: np.ndarray, error: np.ndarray, commands: np.ndarray, dt: float,
                     final_error: float) -> TrackingMetrics:
    iae, ise, mae = integral_errors(error, dt)
    return TrackingMetrics(iae, ise, mae, control_effort(commands, dt), float(final_error), float(np.max(error)))
