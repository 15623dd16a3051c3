"""Python reference of the wheel mapping, the wheel PD loop and encoder odometry.

Exactly the formulas of docs/conventions.md, vectorised with numpy: every argument may be a
scalar or an array (one entry per robot or per sample) and broadcasts. The C firmware
(firmware/core/wheels.c, odometry.c) implements the same functions in float32; the tests in
tests/firmware hold the two to 1e-5.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]

_TWO_POW_32 = 1 << 32
_TWO_POW_31 = 1 << 31


def _positive(name: str, value: float) -> None:
    if not (np.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be a positive finite number, got {value!r}")


@dataclass(frozen=True)
class WheelGeometry:
    """Wheel radius r and track d (wheel to wheel), metres: a robot file's (no defaults)."""

    wheel_radius: float
    track: float

    def __post_init__(self) -> None:
        _positive("wheel_radius", self.wheel_radius)
        _positive("track", self.track)


def wrap_angle(angle: ArrayLike) -> FloatArray:
    """Wrap to (-pi, pi]: pi - mod(pi - a, 2 pi)."""
    a = np.asarray(angle, dtype=np.float64)
    return np.pi - np.mod(np.pi - a, 2.0 * np.pi)


def wheel_speeds(u: ArrayLike, w: ArrayLike, geometry: WheelGeometry) -> tuple[FloatArray, FloatArray]:
    """Body velocity (u m/s, w rad/s) -> (omega_left, omega_right) in rad/s."""
    u_a = np.asarray(u, dtype=np.float64)
    w_a = np.asarray(w, dtype=np.float64)
    half = w_a * geometry.track / 2.0
    return (u_a - half) / geometry.wheel_radius, (u_a + half) / geometry.wheel_radius


def body_velocity(
    omega_left: ArrayLike, omega_right: ArrayLike, geometry: WheelGeometry
) -> tuple[FloatArray, FloatArray]:
    """(omega_left, omega_right) rad/s -> body velocity (u, w)."""
    left = np.asarray(omega_left, dtype=np.float64)
    right = np.asarray(omega_right, dtype=np.float64)
    r = geometry.wheel_radius
    return r * (right + left) / 2.0, r * (right - left) / geometry.track


@dataclass(frozen=True)
class PDGains:
    """Per-wheel PD speed loop: feed-forward kff (s/rad), kp, kd, and the PD period dt_pd (s)."""

    kff: float
    kp: float
    kd: float
    dt_pd: float

    def __post_init__(self) -> None:
        _positive("dt_pd", self.dt_pd)
        for name in ("kff", "kp", "kd"):
            if not np.isfinite(getattr(self, name)):
                raise ValueError(f"{name} must be finite, got {getattr(self, name)!r}")


@dataclass(frozen=True)
class PDState:
    """The previous error of each wheel, and whether a step has run since the reset."""

    e_prev: FloatArray
    primed: NDArray[np.bool_]

    @staticmethod
    def reset(shape: tuple[int, ...] = ()) -> PDState:
        return PDState(np.zeros(shape), np.zeros(shape, dtype=bool))


def pd_step(
    state: PDState, gains: PDGains, omega_target: ArrayLike, omega_measured: ArrayLike
) -> tuple[FloatArray, PDState]:
    """One PD step: duty = clamp(kff t + kp e + kd (e - e_prev) / dt_pd, -1, 1), e = t - m.

    On the first step after a reset e_prev = e (no derivative kick). As in the C code, a
    non-finite result (NaN input) gives duty 0 and resets that wheel's state.
    Returns (duty, new state).
    """
    target = np.asarray(omega_target, dtype=np.float64)
    e = target - np.asarray(omega_measured, dtype=np.float64)
    e_prev = np.where(state.primed, state.e_prev, e)
    with np.errstate(invalid="ignore"):
        duty = gains.kff * target + gains.kp * e + gains.kd * (e - e_prev) / gains.dt_pd
    finite = np.isfinite(duty)
    new_state = PDState(np.where(finite, e, 0.0), np.array(finite, dtype=bool))
    return np.where(finite, np.clip(duty, -1.0, 1.0), 0.0), new_state


@dataclass(frozen=True)
class EncoderConfig:
    """Wheel geometry and encoder counts per wheel revolution: a robot file's (no defaults)."""

    geometry: WheelGeometry
    counts_per_rev: float

    def __post_init__(self) -> None:
        _positive("counts_per_rev", self.counts_per_rev)


@dataclass(frozen=True)
class OdometryState:
    """Axle-centre pose and the encoder counter values it was last updated with."""

    x_c: FloatArray
    y_c: FloatArray
    psi: FloatArray
    counts_left: NDArray[np.uint32]
    counts_right: NDArray[np.uint32]

    @staticmethod
    def start(
        x_c: ArrayLike, y_c: ArrayLike, psi: ArrayLike, counts_left: ArrayLike, counts_right: ArrayLike
    ) -> OdometryState:
        return OdometryState(
            np.asarray(x_c, dtype=np.float64),
            np.asarray(y_c, dtype=np.float64),
            wrap_angle(psi),
            _as_counts(counts_left),
            _as_counts(counts_right),
        )

    def point_h(self, a: float) -> tuple[FloatArray, FloatArray]:
        """The controlled point h, a metres ahead of the axle centre."""
        return self.x_c + a * np.cos(self.psi), self.y_c + a * np.sin(self.psi)


def _as_counts(counts: ArrayLike) -> NDArray[np.uint32]:
    c = np.asarray(counts)
    if c.dtype.kind not in "ui":
        raise ValueError(f"encoder counts must be integers, got dtype {c.dtype}")
    return np.mod(c.astype(np.int64), _TWO_POW_32).astype(np.uint32)


def count_delta(now: ArrayLike, before: ArrayLike) -> NDArray[np.int64]:
    """Signed now - before of wrapping 32-bit counters (the modulo-2^32 difference as int32)."""
    diff = np.mod(_as_counts(now).astype(np.int64) - _as_counts(before).astype(np.int64), _TWO_POW_32)
    return np.where(diff >= _TWO_POW_31, diff - _TWO_POW_32, diff)


def odometry_step(
    state: OdometryState,
    config: EncoderConfig,
    counts_left: ArrayLike,
    counts_right: ArrayLike,
    dt: float,
) -> tuple[OdometryState, FloatArray, FloatArray]:
    """Integrate one step from new counter values. Returns (new state, u_meas, w_meas);
    with dt <= 0 the pose still updates and the velocities are 0."""
    left = _as_counts(counts_left)
    right = _as_counts(counts_right)
    per_count = 2.0 * np.pi * config.geometry.wheel_radius / config.counts_per_rev
    d_left = per_count * count_delta(left, state.counts_left)
    d_right = per_count * count_delta(right, state.counts_right)
    ds = (d_right + d_left) / 2.0
    dpsi = (d_right - d_left) / config.geometry.track
    heading_mid = state.psi + dpsi / 2.0
    new_state = OdometryState(
        state.x_c + ds * np.cos(heading_mid),
        state.y_c + ds * np.sin(heading_mid),
        wrap_angle(state.psi + dpsi),
        left,
        right,
    )
    if dt > 0:
        return new_state, ds / dt, dpsi / dt
    return new_state, np.zeros_like(ds), np.zeros_like(dpsi)
