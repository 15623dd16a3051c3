"""The C MRAC step and the C proposed controller step against the Python reference
(wmrfil.controllers.mrac / proposed, float64) on thousands of random inputs and chained states.

Inputs are float32 values so both sides start from the same numbers; the tolerance is 1e-5
relative to the size of the terms each result sums ("absolute near zero"), as tests/firmware.
"""

from __future__ import annotations

import ctypes

import numpy as np
import pytest

from wmrfil.controllers.base import Observation
from wmrfil.controllers.mrac import MracDesign, MracGains, MracState, Modification
from wmrfil.controllers.proposed import ProposedController, ProposedOptions
from wmrfil.learn import export as ex
from wmrfil.resources import model_path
from wmrfil.learn.onnx_io import read_onnx
from wmrfil.model import Limits
from wmrfil.trajectories import Reference

from . import c_abi
from core_abi import BodyVel, Limiter, MracParams, MracState as CMracState, ProposedInputs, ProposedOutput, \
    ProposedParams, ProposedState, Vec2

from .c_abi import from_mat2, mat2

RTOL = 1e-5


def f32(a: np.ndarray) -> np.ndarray:
    return np.asarray(a, dtype=np.float32).astype(np.float64)


def assert_close(c: np.ndarray, py: np.ndarray, scale: np.ndarray, what: str, rtol: float = RTOL) -> float:
    """Checks |c - py| <= rtol max(|py|, scale); returns the worst error relative to that bound's base."""
    err = np.abs(c - py)
    base = np.maximum(np.abs(py), scale)
    worst = int(np.argmax(err / base))
    assert np.all(err <= rtol * base), (
        f"{what}: C {c.flat[worst]!r} vs Python {py.flat[worst]!r} (error {err.flat[worst]:.3g} > "
        f"{rtol * base.flat[worst]:.3g})")
    return float((err / base).max())


def random_design(rng: np.random.Generator, mode: str) -> MracDesign:
    """Any constants the C code could be given (A_m, P not diagonal), not only the LQR ones."""
    gains = MracGains(gamma_w=float(f32(rng.uniform(0, 20))), gamma_r=float(f32(rng.uniform(0, 20))),
                      modification=Modification(mode), sigma=float(f32(rng.uniform(0, 0.5))),
                      beta_max=float(f32(rng.uniform(0.5, 5))), hedge=bool(rng.integers(2)),
                      normalise=bool(rng.integers(2)))
    a_m = f32(-np.diag(rng.uniform(0.5, 4, 2)) + rng.uniform(-0.3, 0.3, (2, 2)))
    p = f32(np.diag(rng.uniform(0.1, 1, 2)) + rng.uniform(-0.05, 0.05, (2, 2)))
    return MracDesign(-a_m, a_m, p, gains)


def c_mrac_params(d: MracDesign, exact_feedforward: bool = False, dead_zone_m: float = 0.0) -> MracParams:
    g = d.gains
    return MracParams(mat2(d.a_m), mat2(d.p), g.gamma_w, g.gamma_r, g.sigma, g.beta_max,
                      c_abi.MODES[g.modification.value], g.normalise, g.hedge, exact_feedforward, dead_zone_m)


@pytest.mark.parametrize("mode, exact", [("sigma", False), ("projection", False), ("off", False), ("sigma", True)])
def test_mrac_step_matches_python(lib_float: ctypes.CDLL, mode: str, exact: bool) -> None:
    """exact: ProposedOptions.exact_feedforward, the model carried as its offset from the path."""
    rng = np.random.default_rng({"sigma": 1, "projection": 2, "off": 3}[mode] + 10 * exact)
    n_designs, n, steps = 8, 50, 10  # 4000 steps per mode, states chained over 10 steps
    worst, in_dead_zone, outside = 0.0, 0, 0
    for design in range(n_designs):
        d = random_design(rng, mode)
        # the improved controller's dead zone on half the designs, wide enough that |e| (up to
        # about 8 m here) falls inside it for some steps and outside for others
        dead_zone = float(f32(rng.uniform(1.0, 4.0))) if design % 2 else 0.0
        params = c_mrac_params(d, exact, dead_zone)
        ts = float(f32(rng.uniform(0.01, 0.2)))
        py = MracState(f32(rng.uniform(-2, 2, (n, 2, 2))), f32(rng.uniform(-2, 2, (n, 2, 2))),
                       f32(rng.uniform(-3, 3, (n, 2))), rng.integers(0, 2, n).astype(bool),
                       f32(rng.uniform(-0.5, 0.5, (n, 2))))
        cs = [CMracState(mat2(py.beta1[i]), mat2(py.beta2[i]), Vec2(*py.h_m[i]), bool(py.started[i]),
                         Vec2(*py.offset[i])) for i in range(n)]
        for _ in range(steps):
            h, h_ref = f32(rng.uniform(-3, 3, (n, 2))), f32(rng.uniform(-3, 3, (n, 2)))
            r, hedge = f32(rng.uniform(-1.5, 1.5, (n, 2))), f32(rng.uniform(-0.5, 0.5, (n, 2)))
            b1_old, b2_old = py.beta1.copy(), py.beta2.copy()
            hm_old = np.where(py.started[:, None], h_ref + py.offset if exact else py.h_m, h)
            ua_py = py.adaptive_term(h - h_ref, r)
            ua_c = np.array([[v.x, v.y] for v in (lib_float.wmr_mrac_adaptive_term(
                ctypes.byref(cs[i]), Vec2(*(h[i] - h_ref[i])), Vec2(*r[i])) for i in range(n))])
            e_py = py.step(h, h_ref, r, hedge, d, ts, exact_feedforward=exact, dead_zone=dead_zone)
            if dead_zone:
                inside = np.hypot(e_py[:, 0], e_py[:, 1]) < dead_zone
                in_dead_zone, outside = in_dead_zone + int(inside.sum()), outside + int((~inside).sum())
            e_c = np.array([[v.x, v.y] for v in (lib_float.wmr_mrac_step(
                ctypes.byref(cs[i]), ctypes.byref(params), Vec2(*h[i]), Vec2(*h_ref[i]), Vec2(*r[i]),
                Vec2(*hedge[i]), ts) for i in range(n))])
            z = h - h_ref
            az, ar = np.abs(z), np.abs(r)
            ua_scale = np.einsum("nij,nj->ni", np.abs(b1_old), az) + np.einsum("nij,nj->ni", np.abs(b2_old), ar)
            worst = max(worst, assert_close(ua_c, ua_py, ua_scale + 1e-6, "u_a"))
            worst = max(worst, assert_close(e_c, e_py, np.abs(h) + np.abs(hm_old), "e"))
            g_scale = np.abs(e_py) @ np.abs(d.p).T
            for name, old, v, rate in (("beta1", b1_old, az, d.gains.gamma_w), ("beta2", b2_old, ar, d.gains.gamma_r)):
                c_val = np.array([from_mat2(getattr(cs[i], name)) for i in range(n)])
                scale = np.abs(old) + ts * (rate * g_scale[:, :, None] * v[:, None, :] + d.gains.sigma * np.abs(old))
                worst = max(worst, assert_close(c_val, getattr(py, name), scale + 1e-6, name))
            hm_c = np.array([[cs[i].h_m.x, cs[i].h_m.y] for i in range(n)])
            off_c = np.array([[cs[i].offset.x, cs[i].offset.y] for i in range(n)])
            hm_scale = np.abs(hm_old) + ts * (ar + np.abs(hm_old - h_ref) @ np.abs(d.a_m).T + np.abs(hedge))
            worst = max(worst, assert_close(hm_c, py.h_m, hm_scale, "h_m"))
            if exact:  # the model's state is the offset; h_m is this step's h_ref + offset
                worst = max(worst, assert_close(off_c, py.offset, hm_scale + np.abs(h_ref), "offset"))
            # the C result becomes the next step's state on both sides (float32 for both)
            py.beta1 = np.array([from_mat2(c.beta1) for c in cs])
            py.beta2 = np.array([from_mat2(c.beta2) for c in cs])
            py.h_m, py.offset = hm_c, off_c
    assert in_dead_zone > 200 and outside > 200  # both branches of the dead zone ran
    print(f"MRAC {mode}: worst error {worst:.2e} of the terms' size (bound {RTOL:g}); dead zone "
          f"{in_dead_zone} steps inside, {outside} outside")


class ConstantGains:
    def __init__(self, kx: float, ky: float) -> None:
        self.k = np.array([kx, ky])

    def forward(self, x: np.ndarray) -> np.ndarray:
        return np.broadcast_to(self.k, (x.shape[0], 2)).copy()


CASES = {
    # name: (library fixture, Python gain model, nn_enable, mrac mode, acceleration limits, options)
    "float C net vs committed ONNX, sigma": ("lib_float", "onnx", True, "sigma", False, "paper"),
    "float C net, projection, accel limits": ("lib_float", "onnx", True, "projection", True, "paper"),
    "quantised C net vs dequantised net, sigma": ("lib_quantised", "dequantised", True, "sigma", True, "paper"),
    "fixed gains, off": ("lib_float", "fixed", False, "off", True, "paper"),
    # the improved controller: lx from the limits, the law hedge, the 2 cm dead zone
    "improved: float C net, sigma, accel limits": ("lib_float", "onnx", True, "sigma", True, "improved"),
    "improved: quantised C net, projection, accel limits": ("lib_quantised", "dequantised", True, "projection", True,
                                                            "improved"),
}


@pytest.mark.parametrize("case", list(CASES))
def test_proposed_step_matches_python(case: str, request: pytest.FixtureRequest) -> None:
    lib_name, model_kind, nn_enable, mode, accel, option_set = CASES[case]
    lib = request.getfixturevalue(lib_name)
    rng = np.random.default_rng(10 + list(CASES).index(case))
    n, steps, a, dt = 40, 100, 0.2, 0.1  # 4000 steps, each robot's state chained over 100
    limits = Limits(1.75, 1.75, 5.0 if accel else float("inf"), 10.0 if accel else float("inf"))
    if model_kind == "fixed":
        gain_model = ConstantGains(0.7, 1.3)
    else:
        w = read_onnx(model_path())
        gain_model = w if model_kind == "onnx" else ex.firmware_gain_model()
    mrac = MracGains(modification=Modification(mode))
    options = ProposedOptions() if option_set == "improved" else ProposedOptions.paper()
    py = ProposedController(a, limits, gain_model=gain_model, mrac=mrac, options=options)
    py.reset(n)
    params = ProposedParams()
    lib.wmr_proposed_ctl_default_params(ctypes.byref(params))
    params.a, params.nn_enable, params.kx_fixed, params.ky_fixed = a, nn_enable, 0.7, 1.3
    params.limits.u_max, params.limits.w_max = limits.u_max, limits.w_max
    params.limits.du_max, params.limits.dw_max = limits.du_max, limits.dw_max
    params.mrac = c_mrac_params(py.design, options.exact_feedforward, options.dead_zone_m)
    params.law_hedge, params.lx, params.ly = options.law_hedge, py.lx, py.ly
    assert option_set == "paper" or (params.lx > 1.0 and params.law_hedge and params.mrac.dead_zone_m > 0.01)
    states = [ProposedState() for _ in range(n)]
    for s in states:
        lib.wmr_proposed_ctl_reset(ctypes.byref(s))
    # a reference moving on random smooth paths, the robot near it (not a closed loop, so every
    # part of the state space is reached, and saturation happens)
    phase = rng.uniform(0, 2 * np.pi, n)
    # the robot's scatter about the reference: with lx = 1.05 (improved) a 0.3 m scatter would
    # saturate nearly every step, and the unsaturated branch would go untested
    drift = np.zeros((2, n))
    # the improved options' exact feed-forward rebuilds h_m = h_ref + offset every step: float32
    # rounding of |h_ref| ~ 3 m (2e-7 m) enters e and the betas, which stay near 2e-3 here
    beta_floor = 1e-3 if option_set == "paper" else 1e-2
    dead_zone_steps = [0, 0]  # improved: steps with |e| inside and outside the dead zone
    worst: dict[str, float] = {}
    out = ProposedOutput()
    saturated = 0
    for k in range(steps):
        t = k * dt
        x_ref, y_ref = f32(np.cos(0.3 * t + phase) * 3), f32(np.sin(0.5 * t + phase) * 2)
        x_ref_dot = f32(0.8 * np.sin(0.4 * t + 2 * phase) + rng.normal(0, 0.05, n))
        y_ref_dot = f32(0.8 * np.cos(0.3 * t + 3 * phase) + rng.normal(0, 0.05, n))
        if option_set == "paper":
            x_h, y_h = f32(x_ref + rng.normal(0, 0.3, n)), f32(y_ref + rng.normal(0, 0.3, n))
        else:  # a scatter that drifts (AR(1)) within a few cm
            drift = 0.9 * drift + rng.normal(0, 0.01, (2, n))
            x_h, y_h = f32(x_ref + drift[0]), f32(y_ref + drift[1])
        ref = Reference(np.full(n, t), x_ref, y_ref, x_ref_dot, y_ref_dot, np.zeros(n), np.zeros(n))
        psi_ref = f32(ref.psi_ref)
        psi = f32(psi_ref + rng.normal(0, 0.1, n))  # unwrapped near +-pi: the C wraps it for the network
        cmd = py.step(t, Observation(x_h, y_h, psi, np.zeros(n), np.zeros(n)), ref, dt)
        saturated += int(np.sum(np.abs(py._prev - np.stack([cmd.u, cmd.w], -1)).max(-1) > 1e-3))
        c = np.empty((n, 6))
        for i in range(n):
            inp = ProposedInputs(x_h[i], y_h[i], psi[i], x_ref[i], y_ref[i], psi_ref[i], x_ref_dot[i], y_ref_dot[i])
            lib.wmr_proposed_ctl_step(ctypes.byref(states[i]), ctypes.byref(params), ctypes.byref(inp), dt,
                                      ctypes.byref(out))
            assert not (out.faults.nn_invalid or out.faults.nonfinite or out.faults.bad_params)
            c[i] = (out.command.u, out.command.w, out.kx, out.ky, out.beta_norm, out.mrac_error)
            dead_zone_steps[out.mrac_error >= options.dead_zone_m] += 1
        speed = np.abs(x_ref_dot) + np.abs(y_ref_dot) + params.lx + params.ly
        ua = np.abs(c[:, 4]) * (np.abs(x_h - x_ref) + np.abs(y_h - y_ref) + np.abs(x_ref_dot) + np.abs(y_ref_dot))
        for j, (name, py_val, scale) in enumerate((
                ("u", cmd.u, speed + ua), ("w", cmd.w, (speed + ua) / a),
                ("kx", cmd.diagnostics["kx"], np.ones(n)), ("ky", cmd.diagnostics["ky"], np.ones(n)),
                ("beta_norm", cmd.diagnostics["beta_norm"], np.full(n, beta_floor)),
                ("mrac_error", cmd.diagnostics["mrac_error"], np.abs(x_h) + np.abs(y_h)))):
            worst[name] = max(worst.get(name, 0.0), assert_close(c[:, j], py_val, scale, f"{case}: {name} step {k}"))
    if model_kind == "dequantised":  # the kernel twin, with the C's float32 inputs: the same integers
        assert worst["kx"] == 0.0 and worst["ky"] == 0.0, worst
    # the case did exercise the adaptation and, with acceleration limits, the hedge
    assert cmd.diagnostics["beta_norm"].min() > (0.05 if option_set == "paper" else 0.01)
    assert 0.1 * n * steps < saturated < 0.95 * n * steps
    # the open-loop robot here does not move as the law asks, so |e| leaves the dead zone after the
    # first steps (test_mrac_step_matches_python holds both sides of it over hundreds of steps)
    assert option_set == "paper" or min(dead_zone_steps) >= n, dead_zone_steps
    print(f"{case}: saturated {saturated} of {n * steps} steps; |e| in / out of the dead zone {dead_zone_steps}; worst error / terms' size: " + ", ".join(f"{k} {v:.1e}" for k, v in worst.items()))


def test_two_phase_route_with_the_callers_limiter_matches_the_twin_recipe(lib_quantised: ctypes.CDLL) -> None:
    """docs/export.md's twin recipe: ProposedController with `_prev` set to the caller's last
    limited command equals the C command / caller's limiter / update route, also when the caller's
    limiter does not start at rest (a track started while moving)."""
    rng = np.random.default_rng(5)
    a, dt, steps = 0.2, 0.1, 300
    limits = Limits(1.75, 1.75, 1.0, 2.0)
    py = ProposedController(a, limits, gain_model=ex.firmware_gain_model())
    py.reset(1)
    params = ProposedParams()
    lib_quantised.wmr_proposed_ctl_default_params(ctypes.byref(params))
    params.a, params.lx, params.ly = a, py.lx, py.ly
    params.kx_fixed = params.ky_fixed = 0.1  # the fallback gains (unused: the network is on)
    params.limits.u_max, params.limits.w_max = limits.u_max, limits.w_max
    params.limits.du_max, params.limits.dw_max = limits.du_max, limits.dw_max
    state, out = ProposedState(), ProposedOutput()
    lib_quantised.wmr_proposed_ctl_reset(ctypes.byref(state))
    caller = Limiter(BodyVel(0.8, -0.5))  # the wheels still move at TRACK_START
    differs = 0
    for k in range(steps):
        t = k * dt
        x_ref, y_ref, x_ref_dot, y_ref_dot = (f32(np.array([v])) for v in (0.5 * t, np.sin(0.2 * t), 0.5, 0.2 * np.cos(0.2 * t)))
        x_h, y_h = f32(x_ref + rng.normal(0, 0.2, 1) - 0.3), f32(y_ref + rng.normal(0, 0.2, 1))
        ref = Reference(np.array([t]), x_ref, y_ref, x_ref_dot, y_ref_dot, np.zeros(1), np.zeros(1))
        psi = f32(ref.psi_ref + rng.normal(0, 0.2, 1))
        differs += int(k > 0 and np.abs(py._prev[0] - [caller.previous.u, caller.previous.w]).max() > 1e-5)
        py._prev[0] = (caller.previous.u, caller.previous.w)  # the recipe
        cmd = py.step(t, Observation(x_h, y_h, psi, np.zeros(1), np.zeros(1)), ref, dt)
        inp = ProposedInputs(x_h[0], y_h[0], psi[0], x_ref[0], y_ref[0], f32(ref.psi_ref)[0], x_ref_dot[0], y_ref_dot[0])
        lib_quantised.wmr_proposed_ctl_command(ctypes.byref(state), ctypes.byref(params), ctypes.byref(inp),
                                               ctypes.byref(out))
        limited = lib_quantised.wmr_limit_command(ctypes.byref(caller), ctypes.byref(params.limits), out.command, dt)
        lib_quantised.wmr_proposed_ctl_update(ctypes.byref(state), ctypes.byref(params), ctypes.byref(inp), limited,
                                              dt, ctypes.byref(out))
        scale = np.array([2.0, 2.0 / a])
        assert_close(np.array([out.command.u, out.command.w]), np.array([cmd.u[0], cmd.w[0]]), scale, f"step {k}")
        assert_close(np.array([out.beta_norm]), cmd.diagnostics["beta_norm"], np.array([1e-3]), f"beta step {k}")
    assert differs == 0  # after the first step the controller's own copy is the caller's limited command
    # (so the recipe matters at TRACK_START only: there the copy is (0, 0), the caller's (0.8, -0.5))
    assert cmd.diagnostics["beta_norm"][0] > 0.05
