"""Compiled plant kernels for the batched simulator: one control period of RK4 substeps for n robots.

The same arithmetic as `sim.Plant.advance` (eq. 4 / eq. 12 with `Disturbance.delta`), written as one
loop per robot over scalars, so no temporary arrays and sin/cos once per RK4 stage instead of once
per stage and per disturbance call. Every robot has its own true parameters (one array entry per
robot), which is what a parameter sweep needs. numba compiles them on first use and caches the
machine code next to this file (docs/sweep.md says why numba).

Arrays are (rows, n) float64 with the robots along the last axis, one array per kind of data (so
the compiler has few pointers to check for overlap before it vectorises the robot loop):
state (5, n) [x_h, y_h, psi, u, w], updated in place; command (2, n) [u_cmd, w_cmd]; params (6, n)
with the rows below; alpha (6, n).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit


A_ROW, TRACK_ROW, KINEMATIC_AMP_ROW, DYNAMIC_AMP_ROW, SLIP_RATIO_ROW, LATERAL_SLIP_GAIN_ROW = range(6)
PARAM_ROWS = 6


@njit(cache=True, nogil=True)
def _stage_times(t0: float, h: float, substeps: int) -> np.ndarray:
    """(substeps, 3): sin and cos are needed at t_i, t_i + h/2 and t_i + h, exactly as Plant.advance forms them."""
    out = np.empty((substeps, 3))
    for i in range(substeps):
        ti = t0 + i * h
        out[i, 0] = ti + 0.0
        out[i, 1] = ti + h / 2
        out[i, 2] = ti + h
    return out


@njit(cache=True, nogil=True)
def advance_kinematic(state: np.ndarray, command: np.ndarray, params: np.ndarray, t0: float, period: float,
                      substeps: int) -> None:
    """Eq. 4 for the point h with the commanded (u, w) held, plus the lateral delta_x, delta_y.

    psi' = w is constant over the period, so RK4's second and third stages share one heading and
    the heading advances by the fixed angle h/2 w each half step: sin/cos follow by rotation (one
    sin/cos of psi and one of h/2 w per robot and period) instead of two libm calls per substep.
    The robot loop is innermost and branch-free, so the compiler vectorises it.
    """
    h = period / substeps
    h6 = h / 6
    times = _stage_times(t0, h, substeps)
    sin_t = np.sin(times)
    n = state.shape[1]
    work = np.empty((5, n))  # cos psi, sin psi, cos h/2 w, sin h/2 w, lateral skid speed
    for j in range(n):
        state[3, j], state[4, j] = command[0, j], command[1, j]
        work[0, j], work[1, j] = math.cos(state[2, j]), math.sin(state[2, j])
        half = h / 2 * state[4, j]
        if abs(half) <= SMALL_ANGLE:
            work[3, j], work[2, j] = _small_sin_cos(half)
        else:
            work[3, j], work[2, j] = math.sin(half), math.cos(half)
        work[4, j] = params[LATERAL_SLIP_GAIN_ROW, j] * state[3, j] * state[4, j]
    for i in range(substeps):
        st1, st2, st4 = sin_t[i, 0], sin_t[i, 1], sin_t[i, 2]
        for j in range(n):
            uj, wj, aj = state[3, j], state[4, j], params[A_ROW, j]
            cj, sj, chj, shj, skid = work[0, j], work[1, j], work[2, j], work[3, j], work[4, j]
            amp = params[KINEMATIC_AMP_ROW, j]
            # stage 1 at psi; stages 2 and 3 at psi + h/2 w; stage 4 at psi + h w
            c2 = cj * chj - sj * shj
            s2 = sj * chj + cj * shj
            c4 = c2 * chj - s2 * shj
            s4 = s2 * chj + c2 * shj
            lat1 = amp * st1 + skid
            lat2 = amp * st2 + skid
            lat4 = amp * st4 + skid
            k1x = uj * cj - aj * wj * sj + (-lat1 * sj)
            k1y = uj * sj + aj * wj * cj + lat1 * cj
            k2x = uj * c2 - aj * wj * s2 + (-lat2 * s2)
            k2y = uj * s2 + aj * wj * c2 + lat2 * c2
            k4x = uj * c4 - aj * wj * s4 + (-lat4 * s4)
            k4y = uj * s4 + aj * wj * c4 + lat4 * c4
            state[0, j] = state[0, j] + h6 * (k1x + 2 * k2x + 2 * k2x + k4x)
            state[1, j] = state[1, j] + h6 * (k1y + 2 * k2y + 2 * k2y + k4y)
            state[2, j] = state[2, j] + h6 * (wj + 2 * wj + 2 * wj + wj)
            work[0, j], work[1, j] = c4, s4


SMALL_ANGLE = 1.0  # |angle| [rad] up to which _small_sin_cos's series is exact to 1e-17


@njit(cache=True, nogil=True, inline="always")
def _small_sin_cos(d: float) -> tuple[float, float]:
    """sin d, cos d by their Taylor series to d^17 / d^18: error below 1e-17 for |d| <= 1.

    Branch-free, so loops over robots that call it vectorise; callers flag |d| > SMALL_ANGLE.
    """
    d2 = d * d
    sin_d = d * (1.0 - d2 / 6.0 * (1.0 - d2 / 20.0 * (1.0 - d2 / 42.0 * (1.0 - d2 / 72.0 * (
        1.0 - d2 / 110.0 * (1.0 - d2 / 156.0 * (1.0 - d2 / 210.0 * (1.0 - d2 / 272.0))))))))
    cos_d = 1.0 - d2 / 2.0 * (1.0 - d2 / 12.0 * (1.0 - d2 / 30.0 * (1.0 - d2 / 56.0 * (
        1.0 - d2 / 90.0 * (1.0 - d2 / 132.0 * (1.0 - d2 / 182.0 * (1.0 - d2 / 240.0 * (1.0 - d2 / 306.0))))))))
    return sin_d, cos_d


@njit(cache=True, nogil=True, inline="always")
def _rotate(c: float, s: float, angle: float) -> tuple[float, float]:
    """(cos, sin) of heading + angle from (cos, sin) of heading."""
    sd, cd = _small_sin_cos(angle)
    return c * cd - s * sd, s * cd + c * sd


@njit(cache=True, nogil=True, inline="always")
def _dynamic_rates(c: float, s: float, u: float, w: float, a: float, q0: float, q1: float, q2: float, q3: float,
                   q4: float, q5: float, q6: float, q7: float, half_track: float, sin_t: float, cos_t: float,
                   lat_amp: float, dyn_amp: float, slip: float, slip_on: float, lat_gain: float
                   ) -> tuple[float, float, float, float, float]:
    """Eq. 12 plus Disturbance.delta at heading (cos, sin) = (c, s), term by term in the reference's
    order. q0..q7 are the period's quotients (_quotients); slip_on is 1.0 where the slip terms
    act (the reference's `if slip_ratio`), 0.0 elsewhere, so the body has no branch."""
    lateral = lat_amp * sin_t + lat_gain * u * w
    dv = dyn_amp * (2 * sin_t + cos_t)
    dw = dyn_amp * (2 * cos_t - sin_t)
    slip_left = -slip * (u - w * half_track)
    slip_right = -slip * (u + w * half_track)
    dv = dv + slip_on * (q6 * (slip_left + slip_right))
    dw = dw + slip_on * (q7 * (slip_right - slip_left) - q3 * lateral)
    fx = u * c - a * w * s + (-lateral * s)
    fy = u * s + a * w * c + lateral * c
    fu = q0 * w * w - q1 * u + q2 + dv
    fw = -q3 * u * w - q4 * w + q5 + dw
    return fx, fy, w, fu, fw


@njit(cache=True, nogil=True)
def _quotients(alpha: np.ndarray, params: np.ndarray, command: np.ndarray) -> np.ndarray:
    """(8, n): the divisions of eq. 12 and of the slip terms, the values the reference forms at each call."""
    n = alpha.shape[1]
    q = np.empty((8, n))
    for j in range(n):
        a1, a2, a3, a4, a5, a6 = alpha[0, j], alpha[1, j], alpha[2, j], alpha[3, j], alpha[4, j], alpha[5, j]
        q[0, j], q[1, j], q[2, j] = a3 / a1, a4 / a1, command[0, j] / a1
        q[3, j], q[4, j], q[5, j] = a5 / a2, a6 / a2, command[1, j] / a2
        q[6, j], q[7, j] = a4 / (2 * a1), a6 / (a2 * params[TRACK_ROW, j])
    return q


@njit(cache=True, nogil=True, inline="always")
def _robot_constants(params: np.ndarray, q: np.ndarray, j: int) -> tuple:  # type: ignore[type-arg]
    sl = params[SLIP_RATIO_ROW, j]
    return (params[A_ROW, j], params[TRACK_ROW, j] * 0.5, params[KINEMATIC_AMP_ROW, j],
            params[DYNAMIC_AMP_ROW, j], sl, 1.0 if sl != 0.0 else 0.0, params[LATERAL_SLIP_GAIN_ROW, j],
            q[0, j], q[1, j], q[2, j], q[3, j], q[4, j], q[5, j], q[6, j], q[7, j])


@njit(cache=True, nogil=True)
def _advance_dynamic_libm(j: int, state: np.ndarray, params: np.ndarray, q: np.ndarray, sin_t: np.ndarray,
                          cos_t: np.ndarray, h: float, substeps: int) -> None:
    """Robot j over the period with libm sin/cos at every stage (for yaw rates beyond the series)."""
    h2, h6 = h / 2, h / 6
    aj, ht, la, da, sl, on, lg, q0, q1, q2, q3, q4, q5, q6, q7 = _robot_constants(params, q, j)
    xj, yj, pj, uj, wj = state[0, j], state[1, j], state[2, j], state[3, j], state[4, j]
    for i in range(substeps):
        s0, c0, s1, c1, s2, c2 = sin_t[i, 0], cos_t[i, 0], sin_t[i, 1], cos_t[i, 1], sin_t[i, 2], cos_t[i, 2]
        k1x, k1y, k1p, k1u, k1w = _dynamic_rates(math.cos(pj), math.sin(pj), uj, wj, aj, q0, q1, q2, q3, q4, q5,
                                                 q6, q7, ht, s0, c0, la, da, sl, on, lg)
        p2 = pj + h2 * k1p
        k2x, k2y, k2p, k2u, k2w = _dynamic_rates(math.cos(p2), math.sin(p2), uj + h2 * k1u, wj + h2 * k1w, aj, q0,
                                                 q1, q2, q3, q4, q5, q6, q7, ht, s1, c1, la, da, sl, on, lg)
        p3 = pj + h2 * k2p
        k3x, k3y, k3p, k3u, k3w = _dynamic_rates(math.cos(p3), math.sin(p3), uj + h2 * k2u, wj + h2 * k2w, aj, q0,
                                                 q1, q2, q3, q4, q5, q6, q7, ht, s1, c1, la, da, sl, on, lg)
        p4 = pj + h * k3p
        k4x, k4y, k4p, k4u, k4w = _dynamic_rates(math.cos(p4), math.sin(p4), uj + h * k3u, wj + h * k3w, aj, q0,
                                                 q1, q2, q3, q4, q5, q6, q7, ht, s2, c2, la, da, sl, on, lg)
        xj = xj + h6 * (k1x + 2 * k2x + 2 * k3x + k4x)
        yj = yj + h6 * (k1y + 2 * k2y + 2 * k3y + k4y)
        pj = pj + h6 * (k1p + 2 * k2p + 2 * k3p + k4p)
        uj = uj + h6 * (k1u + 2 * k2u + 2 * k3u + k4u)
        wj = wj + h6 * (k1w + 2 * k2w + 2 * k3w + k4w)
    state[0, j], state[1, j], state[2, j], state[3, j], state[4, j] = xj, yj, pj, uj, wj


@njit(cache=True, nogil=True)
def advance_dynamic(state: np.ndarray, command: np.ndarray, alpha: np.ndarray, params: np.ndarray, t0: float,
                    period: float, substeps: int) -> None:
    """Eq. 12 with the velocity references held over the period.

    Each RK4 stage's heading is the substep's heading plus a small angle (h/2 or h times a yaw
    rate), so its sin/cos follow by rotating the substep's (cos, sin) by that angle with a short
    series; one libm sin/cos per robot and period starts the chain. The substep loop is outside
    and the robot loop inside, branch-free, so the compiler vectorises it. A robot whose stage
    angles ever sum past SMALL_ANGLE in a substep (yaw rate above about 16 rad/s at h = 0.02 s),
    or whose state is not finite, is redone with libm at every stage.
    """
    h = period / substeps
    h2, h6 = h / 2, h / 6
    times = _stage_times(t0, h, substeps)
    sin_t, cos_t = np.sin(times), np.cos(times)
    n = state.shape[1]
    q = _quotients(alpha, params, command)
    start = state.copy()
    work = np.empty((2, n))  # cos psi, sin psi
    for j in range(n):
        work[0, j], work[1, j] = math.cos(state[2, j]), math.sin(state[2, j])
    for i in range(substeps):
        s0, c0, s1, c1, s2, c2 = sin_t[i, 0], cos_t[i, 0], sin_t[i, 1], cos_t[i, 1], sin_t[i, 2], cos_t[i, 2]
        for j in range(n):
            aj, ht, la, da, sl, on, lg, q0, q1, q2, q3, q4, q5, q6, q7 = _robot_constants(params, q, j)
            uj, wj, cj, sj = state[3, j], state[4, j], work[0, j], work[1, j]
            k1x, k1y, k1p, k1u, k1w = _dynamic_rates(cj, sj, uj, wj, aj, q0, q1, q2, q3, q4, q5, q6, q7, ht,
                                                     s0, c0, la, da, sl, on, lg)
            d2 = h2 * k1p
            cs, ss = _rotate(cj, sj, d2)
            k2x, k2y, k2p, k2u, k2w = _dynamic_rates(cs, ss, uj + h2 * k1u, wj + h2 * k1w, aj, q0, q1, q2, q3, q4,
                                                     q5, q6, q7, ht, s1, c1, la, da, sl, on, lg)
            d3 = h2 * k2p
            cs, ss = _rotate(cj, sj, d3)
            k3x, k3y, k3p, k3u, k3w = _dynamic_rates(cs, ss, uj + h2 * k2u, wj + h2 * k2w, aj, q0, q1, q2, q3, q4,
                                                     q5, q6, q7, ht, s1, c1, la, da, sl, on, lg)
            d4 = h * k3p
            cs, ss = _rotate(cj, sj, d4)
            k4x, k4y, k4p, k4u, k4w = _dynamic_rates(cs, ss, uj + h * k3u, wj + h * k3w, aj, q0, q1, q2, q3, q4,
                                                     q5, q6, q7, ht, s2, c2, la, da, sl, on, lg)
            turn = h6 * (k1p + 2 * k2p + 2 * k3p + k4p)
            state[0, j] = state[0, j] + h6 * (k1x + 2 * k2x + 2 * k3x + k4x)
            state[1, j] = state[1, j] + h6 * (k1y + 2 * k2y + 2 * k3y + k4y)
            # a stage angle past the series' range marks the robot by a NaN heading (a select, not a
            # branch or another store, which would keep the loop from vectorising); redone below
            marker = 0.0 if abs(d2) + abs(d3) + abs(d4) + abs(turn) <= SMALL_ANGLE else math.nan
            state[2, j] = state[2, j] + turn + marker
            state[3, j] = uj + h6 * (k1u + 2 * k2u + 2 * k3u + k4u)
            state[4, j] = wj + h6 * (k1w + 2 * k2w + 2 * k3w + k4w)
            work[0, j], work[1, j] = _rotate(cj, sj, turn)
    for j in range(n):
        if not state[2, j] == state[2, j]:
            for r in range(5):
                state[r, j] = start[r, j]
            _advance_dynamic_libm(j, state, params, q, sin_t, cos_t, h, substeps)
