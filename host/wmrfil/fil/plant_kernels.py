"""The emulator plants' integrator: one RK4 (compiled, and a plain-Python reference), and the
compiled right-hand sides of the motor-level plant (fil/motor_plant.py) and the eq.-12-level plant
(fil/eq12_plant.py), each a term-by-term copy of its plant's plain-Python `derivative`.

State s = (x, y, psi, u, w, angle_l, angle_r): axle centre, heading, speeds, wheel angles. A
right-hand side is `rates(t, psi, u, w, p, q, c)`: only psi, u, w enter it, so the compiled stages
carry those three; p, q are the two inputs held over the call (the motor plant's duties, the
eq.-12 plant's speed setpoints), c the plant's constants in its `*_CONSTANTS` order. The entry
points take and return (t, *s) as scalars: no array to fill and read back per call.

Why all the compiled code sits in this one file: numba's cache (`cache=True`) keys machine code
to the content of the file that defines the cached function, so a cached kernel that inlines code
from another file keeps its old machine code when only that other file changes (seen on numba
0.68). Why `_rk4` gets the right-hand side as an argument but is called only from the cached entry
points here, with the rates as module globals: a dispatcher passed in from Python is typed on every
call (8x the call cost of a plain one) and its machine code is not found in the cache by the next
process; a cached function that calls a non-inlined one with it cannot be cached at all ("uses
dynamic globals"). Inlined (`inline="always"`), each entry point compiles to the loop that was
written out once per plant before, bit for bit.
"""
from __future__ import annotations

import math
from typing import Callable

import numpy as np
from numba import njit

State = tuple[float, float, float, float, float, float, float, float]  # t, then s


@njit(nogil=True, inline="always")
def _rk4(rates, t: float, x: float, y: float, psi: float, u: float, w: float, al: float,  # type: ignore[no-untyped-def]
         ar: float, p: float, q: float, h: float, n: int, c: np.ndarray) -> State:
    """n RK4 substeps of h from (t, s), p and q held: the new (t, s)."""
    h2, h6 = h / 2, h / 6
    for _ in range(n):
        a1, b1, p1, u1, w1, l1, r1 = rates(t, psi, u, w, p, q, c)
        a2, b2, p2, u2, w2, l2, r2 = rates(t + h2, psi + h2 * p1, u + h2 * u1, w + h2 * w1, p, q, c)
        a3, b3, p3, u3, w3, l3, r3 = rates(t + h2, psi + h2 * p2, u + h2 * u2, w + h2 * w2, p, q, c)
        a4, b4, p4, u4, w4, l4, r4 = rates(t + h, psi + h * p3, u + h * u3, w + h * w3, p, q, c)
        x = x + h6 * (a1 + 2 * a2 + 2 * a3 + a4)
        y = y + h6 * (b1 + 2 * b2 + 2 * b3 + b4)
        psi = psi + h6 * (p1 + 2 * p2 + 2 * p3 + p4)
        u = u + h6 * (u1 + 2 * u2 + 2 * u3 + u4)
        w = w + h6 * (w1 + 2 * w2 + 2 * w3 + w4)
        al = al + h6 * (l1 + 2 * l2 + 2 * l3 + l4)
        ar = ar + h6 * (r1 + 2 * r2 + 2 * r3 + r4)
        t += h
    return t, x, y, psi, u, w, al, ar


def rk4_reference(f: Callable[..., tuple[float, ...]], t: float, s: tuple[float, ...], p: float, q: float,
                  h: float, n: int) -> tuple[float, tuple[float, ...]]:
    """`_rk4` in plain Python on the whole state through f(t, s, p, q) (a plant's `derivative`):
    what the compiled integrator is tested against. Returns (t, s)."""
    for _ in range(n):
        k1 = f(t, s, p, q)
        k2 = f(t + h / 2, tuple(a + h / 2 * k for a, k in zip(s, k1)), p, q)
        k3 = f(t + h / 2, tuple(a + h / 2 * k for a, k in zip(s, k2)), p, q)
        k4 = f(t + h, tuple(a + h * k for a, k in zip(s, k3)), p, q)
        s = tuple(a + h / 6 * (q1 + 2 * q2 + 2 * q3 + q4) for a, q1, q2, q3, q4 in zip(s, k1, k2, k3, k4))
        t += h
    return t, s


# -- the motor-level plant (MotorLevelPlant.derivative): p, q = the duties ----------------------

# constants of the right-hand side, in this order, as _motor_rates reads them
MOTOR_CONSTANTS = ("wheel_radius", "track", "mass", "com_offset", "k_elec", "supply_voltage", "back_emf_constant",
                   "viscous_friction", "mass_eff", "inertia_eff", "grip", "kinematic_amp", "lateral_slip_gain",
                   "dynamic_amp")


@njit(cache=True, nogil=True, inline="always")
def _motor_rates(t: float, psi: float, u: float, w: float, dl: float, dr: float, c: np.ndarray
                 ) -> tuple[float, float, float, float, float, float, float]:
    """MotorLevelPlant.derivative, term by term in its order (c: the MOTOR_CONSTANTS values)."""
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
def advance_motor(t: float, x: float, y: float, psi: float, u: float, w: float, al: float, ar: float, dl: float,
                  dr: float, h: float, n: int, c: np.ndarray) -> State:
    """n RK4 substeps of h of the motor-level plant from (t, s), duties held: the new (t, s)."""
    return _rk4(_motor_rates, t, x, y, psi, u, w, al, ar, dl, dr, h, n, c)


# -- the eq.-12-level plant (Eq12Plant.derivative): p, q = the speed setpoints u_ref, w_ref -----

# constants of the right-hand side, in this order, as _eq12_rates reads them
EQ12_CONSTANTS = ("a1", "a2", "a3", "a4", "a5", "a6", "track", "kinematic_amp", "lateral_slip_gain", "dynamic_amp",
                  "slip_ratio", "wheel_radius")


@njit(cache=True, nogil=True, inline="always")
def _eq12_rates(t: float, psi: float, u: float, w: float, u_ref: float, w_ref: float, c: np.ndarray
                ) -> tuple[float, float, float, float, float, float, float]:
    """Eq12Plant.derivative, term by term (c: the EQ12_CONSTANTS values)."""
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
def advance_eq12(t: float, x: float, y: float, psi: float, u: float, w: float, al: float, ar: float, u_ref: float,
                 w_ref: float, h: float, n: int, c: np.ndarray) -> State:
    """n RK4 substeps of h of the eq.-12-level plant from (t, s), setpoints held: the new (t, s)."""
    return _rk4(_eq12_rates, t, x, y, psi, u, w, al, ar, u_ref, w_ref, h, n, c)
