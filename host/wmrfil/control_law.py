"""The tanh-saturated kinematic law (paper eq. 41) and the command limiter, numpy-vectorised.

These are the Python references of firmware/core; docs/conventions.md fixes both.
"""
from __future__ import annotations

import numpy as np

from .model import Limits

SATURATION = 0.1  # eq. 41's lx = ly [m/s], paper table 2


def kinematic_law(x_e: np.ndarray, y_e: np.ndarray, psi: np.ndarray, x_ref_dot: np.ndarray, y_ref_dot: np.ndarray,
                  kx: np.ndarray | float, ky: np.ndarray | float, lx: float, ly: float,
                  a: float) -> tuple[np.ndarray, np.ndarray]:
    """Eq. 41: velocity commands (u, w) that drive the point h onto the reference.

    x_e, y_e: reference minus position of h (world frame); x_ref_dot, y_ref_dot: reference velocity.
    Near the path the closed loop of the point h is x_e' = -kx x_e (kinematic plant); far from
    it the correction saturates at lx, ly [m/s].
    """
    cx, cy = law_correction(x_e, y_e, kx, ky, lx, ly)
    px, py = x_ref_dot + cx, y_ref_dot + cy
    c, s = np.cos(psi), np.sin(psi)
    return c * px + s * py, (-s * px + c * py) / a


def law_correction(x_e: np.ndarray, y_e: np.ndarray, kx: np.ndarray | float, ky: np.ndarray | float, lx: float,
                   ly: float) -> tuple[np.ndarray, np.ndarray]:
    """Eq. 41's saturated correction of the velocity of h, world frame: (lx tanh(kx x_e / lx), ...)."""
    return lx * np.tanh(kx / lx * x_e), ly * np.tanh(ky / ly * y_e)


def point_velocity_to_command(vx: np.ndarray, vy: np.ndarray, psi: np.ndarray,
                              a: float) -> tuple[np.ndarray, np.ndarray]:
    """Inverse of h' = J(psi) (u, w): the (u, w) that move the point h with velocity (vx, vy)."""
    c, s = np.cos(psi), np.sin(psi)
    return c * vx + s * vy, (-s * vx + c * vy) / a


def limit_command(u: np.ndarray, w: np.ndarray, u_prev: np.ndarray, w_prev: np.ndarray, limits: Limits,
                  dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Speed bounds, then acceleration bounds relative to the previous limited command."""
    u = np.clip(u, -limits.u_max, limits.u_max)
    w = np.clip(w, -limits.w_max, limits.w_max)
    if np.isfinite(limits.du_max):
        u = np.clip(u, u_prev - limits.du_max * dt, u_prev + limits.du_max * dt)
    if np.isfinite(limits.dw_max):
        w = np.clip(w, w_prev - limits.dw_max * dt, w_prev + limits.dw_max * dt)
    return u, w
