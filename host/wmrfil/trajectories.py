"""Reference paths of the paper (eq. 44-47) and paths read from CSV files.

Every path gives, for an array of times, the position of the point h it asks for and the first
and second time derivatives (the kinematic law feeds the first forward; the adaptive dynamic
controller differentiates the commands it produces, so it needs no second derivative of its own).
"""
from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import numpy as np

from .errors import InputError


@dataclass(frozen=True)
class Reference:
    """Reference samples at times t (all arrays of the shape of t)."""

    t: np.ndarray
    x_ref: np.ndarray
    y_ref: np.ndarray
    x_ref_dot: np.ndarray
    y_ref_dot: np.ndarray
    x_ref_ddot: np.ndarray
    y_ref_ddot: np.ndarray

    @property
    def psi_ref(self) -> np.ndarray:
        """Heading of the path's tangent."""
        return np.arctan2(self.y_ref_dot, self.x_ref_dot)

    @property
    def speed(self) -> np.ndarray:
        return np.hypot(self.x_ref_dot, self.y_ref_dot)

    @property
    def turn_rate(self) -> np.ndarray:
        """d psi / dt of the tangent (0 where the path stands still)."""
        v2 = self.x_ref_dot**2 + self.y_ref_dot**2
        num = self.x_ref_dot * self.y_ref_ddot - self.y_ref_dot * self.x_ref_ddot
        return np.divide(num, v2, out=np.zeros_like(v2), where=v2 > 1e-12)


class Trajectory(Protocol):
    name: str
    default_duration: float

    def sample(self, t: np.ndarray | float) -> Reference: ...


def _as_times(t: np.ndarray | float) -> np.ndarray:
    return np.asarray(t, dtype=float)


@dataclass(frozen=True)
class Circle:
    """Eq. 44: (R cos(rate t), R sin(rate t)); the paper has R = 1 m, rate = 1 rad/s."""

    radius: float = 1.0
    rate: float = 1.0
    name: str = "circle"
    default_duration: float = 30.0

    def sample(self, t: np.ndarray | float) -> Reference:
        t = _as_times(t)
        r, k = self.radius, self.rate
        c, s = np.cos(k * t), np.sin(k * t)
        return Reference(t, r * c, r * s, -r * k * s, r * k * c, -r * k * k * c, -r * k * k * s)


@dataclass(frozen=True)
class Lemniscate:
    """Eq. 45: (s sin t cos t, s (0.5 cos t - 0.5)) with scale s = 1 in the paper."""

    scale: float = 1.0
    name: str = "lemniscate"
    default_duration: float = 30.0

    def sample(self, t: np.ndarray | float) -> Reference:
        t = _as_times(t)
        k = self.scale
        s2, c2 = np.sin(2 * t), np.cos(2 * t)
        return Reference(t, k * 0.5 * s2, k * (0.5 * np.cos(t) - 0.5), k * c2, -k * 0.5 * np.sin(t),
                         -2 * k * s2, -k * 0.5 * np.cos(t))


@dataclass(frozen=True)
class Line:
    """Eq. 46: (t, m t) with slope m = 1 in the paper."""

    slope: float = 1.0
    name: str = "line"
    default_duration: float = 20.0

    def sample(self, t: np.ndarray | float) -> Reference:
        t = _as_times(t)
        z = np.zeros_like(t)
        return Reference(t, t.copy(), self.slope * t, z + 1.0, z + self.slope, z, z.copy())


@dataclass(frozen=True)
class Step:
    """Eq. 47: x = t; y = 0 before 35 s, 1 until 65 s, -1 after. The jumps are not fed forward."""

    times: tuple[float, ...] = (35.0, 65.0)
    levels: tuple[float, ...] = (0.0, 1.0, -1.0)
    name: str = "step"
    default_duration: float = 90.0

    def __post_init__(self) -> None:
        if len(self.levels) != len(self.times) + 1:
            raise ValueError("a step path needs one more level than step times")

    def sample(self, t: np.ndarray | float) -> Reference:
        t = _as_times(t)
        y = np.asarray(self.levels)[np.searchsorted(np.asarray(self.times), t, side="right")]
        z = np.zeros_like(t)
        return Reference(t, t.copy(), y.astype(float), z + 1.0, z.copy(), z.copy(), z.copy())


class PathFileError(InputError):
    """A path file that cannot be used; the message names the file and, where known, the line."""


class CsvPath:
    """A path from a CSV file with columns t, x, y (a header line naming them).

    A cubic spline through the points gives the velocity and acceleration; before the first
    time the path waits at its first point, after the last it holds the last point.
    """

    def __init__(self, t_knots: np.ndarray, x_knots: np.ndarray, y_knots: np.ndarray, name: str = "csv") -> None:
        from scipy.interpolate import CubicSpline  # scipy only for file paths: keeps start-up quick

        self.t_knots, self.x_knots, self.y_knots, self.name = t_knots, x_knots, y_knots, name
        bc = "natural" if len(t_knots) > 2 else "not-a-knot"
        self._sx = CubicSpline(t_knots, x_knots, bc_type=bc)
        self._sy = CubicSpline(t_knots, y_knots, bc_type=bc)

    @property
    def default_duration(self) -> float:
        return float(self.t_knots[-1])

    @staticmethod
    def load(path: str | Path) -> "CsvPath":
        from . import input_limits as limits
        path, text = limits.read_text_file(path, "CSV path file", PathFileError)
        rows = list(csv.reader(text.splitlines()))
        if not rows:
            raise PathFileError(f"{path}: empty file (expected a header t,x,y and rows)")
        header = [h.strip().lower() for h in rows[0]]
        try:
            cols = [header.index(c) for c in ("t", "x", "y")]
        except ValueError:
            raise PathFileError(f"{path}:1: header must name the columns t, x, y (got {','.join(rows[0])})") from None
        data: list[tuple[float, ...]] = []
        for lineno, row in enumerate(rows[1:], start=2):
            if not row or all(not cell.strip() for cell in row):
                continue
            if len(row) < len(header):
                raise PathFileError(f"{path}:{lineno}: expected {len(header)} columns, got {len(row)}")
            try:
                values = tuple(float(row[c]) for c in cols)
            except ValueError:
                raise PathFileError(f"{path}:{lineno}: not a number in '{','.join(row)}'") from None
            if not all(math.isfinite(v) for v in values):
                raise PathFileError(f"{path}:{lineno}: values must be finite")
            if data and values[0] <= data[-1][0]:
                raise PathFileError(f"{path}:{lineno}: time {values[0]:g} does not increase (previous {data[-1][0]:g})")
            if not (0.0 <= values[0] <= limits.MAX_DURATION_S):
                raise PathFileError(f"{path}:{lineno}: time {values[0]:g} s outside [0, {limits.MAX_DURATION_S:g}] s "
                                    f"(a path lasts at most one hour)")
            if max(abs(values[1]), abs(values[2])) > limits.MAX_PATH_COORD_M:
                raise PathFileError(f"{path}:{lineno}: coordinate beyond {limits.MAX_PATH_COORD_M:g} m")
            if data and math.hypot(values[1] - data[-1][1], values[2] - data[-1][2]) > \
                    limits.MAX_PATH_SPEED * (values[0] - data[-1][0]):
                raise PathFileError(f"{path}:{lineno}: the path moves faster than {limits.MAX_PATH_SPEED:g} m/s "
                                    f"from the previous row")
            data.append(values)
        if len(data) < 2:
            raise PathFileError(f"{path}: needs at least 2 rows of t,x,y")
        if data[-1][0] < limits.MIN_DURATION_S:
            raise PathFileError(f"{path}: the path ends at t = {data[-1][0]:g} s, before one control period "
                                f"({limits.MIN_DURATION_S:g} s)")
        arr = np.array(data)
        return CsvPath(arr[:, 0], arr[:, 1], arr[:, 2], name=path.stem)

    def sample(self, t: np.ndarray | float) -> Reference:
        t = _as_times(t)
        tc = np.clip(t, self.t_knots[0], self.t_knots[-1])
        moving = (t >= self.t_knots[0]) & (t <= self.t_knots[-1])
        sx, sy = self._sx, self._sy
        return Reference(t, sx(tc), sy(tc), sx(tc, 1) * moving, sy(tc, 1) * moving,
                         sx(tc, 2) * moving, sy(tc, 2) * moving)


PAPER_PATHS = ("circle", "lemniscate", "line", "step")


def trajectory_by_name(name: str) -> Trajectory:
    """One of the paper's paths by name, or a CSV file path (anything ending in .csv)."""
    builtin: dict[str, Trajectory] = {"circle": Circle(), "lemniscate": Lemniscate(), "line": Line(), "step": Step()}
    if name in builtin:
        return builtin[name]
    if name.lower().endswith(".csv"):
        return CsvPath.load(name)
    raise PathFileError(f"unknown trajectory '{name}' (known: {', '.join(PAPER_PATHS)}, or a FILE.csv)")
