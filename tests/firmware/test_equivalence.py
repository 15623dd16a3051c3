"""The C core (firmware/core, float32) against the Python reference (float64) on random inputs.

Inputs are drawn as float32 values so both sides start from the same numbers; the tolerance is
1e-5 relative to the size of the terms each result sums (which is "absolute near zero").
"""

from __future__ import annotations

import ctypes

import numpy as np
import pytest

from wmrfil import wheels

from core_abi import (
    PATH_KINDS, BodyVel, EncoderConfig, Geometry, KinGains, Limiter, Limits, Odometry, Path,
    PdGains, PdState, WheelSpeeds, bind,
)

N = 4000
RTOL = 1e-5


@pytest.fixture(scope="module")
def lib(corelib: ctypes.CDLL) -> ctypes.CDLL:
    return bind(corelib)


def f32(rng: np.random.Generator, low: float, high: float, n: int = N) -> np.ndarray:
    """Uniform samples rounded to float32 (returned as float64 holding float32 values)."""
    return rng.uniform(low, high, n).astype(np.float32).astype(np.float64)


def assert_close(c: np.ndarray, py: np.ndarray, scale: np.ndarray, what: str) -> None:
    err = np.abs(c - py)
    bound = RTOL * np.maximum(np.abs(py), scale)
    worst = int(np.argmax(err - bound))
    assert np.all(err <= bound), (
        f"{what}: C {c[worst]!r} vs Python {py[worst]!r} (error {err[worst]:.3g} > {bound[worst]:.3g})"
    )


def angle_diff(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.abs(np.angle(np.exp(1j * (a - b))))


def test_wheel_mapping_matches_python(lib: ctypes.CDLL) -> None:
    rng = np.random.default_rng(1)
    r, d = f32(rng, 0.02, 0.2), f32(rng, 0.1, 0.6)
    u, w = f32(rng, -2.0, 2.0), f32(rng, -4.0, 4.0)
    c_left, c_right, c_u, c_w = (np.empty(N) for _ in range(4))
    for i in range(N):
        geo = Geometry(r[i], d[i])
        ws = lib.wmr_wheels_from_body(BodyVel(u[i], w[i]), ctypes.byref(geo))
        c_left[i], c_right[i] = ws.left, ws.right
        back = lib.wmr_body_from_wheels(WheelSpeeds(ws.left, ws.right), ctypes.byref(geo))
        c_u[i], c_w[i] = back.u, back.w
    terms = (np.abs(u) + np.abs(w) * d / 2) / r
    py_left = (u - w * d / 2) / r
    py_right = (u + w * d / 2) / r
    # The reference module itself on the same numbers (one geometry per call, so per sample).
    ref_left, ref_right = np.empty(N), np.empty(N)
    ref_u, ref_w = np.empty(N), np.empty(N)
    for i in range(N):
        g = wheels.WheelGeometry(r[i], d[i])
        ref_left[i], ref_right[i] = wheels.wheel_speeds(u[i], w[i], g)
        ref_u[i], ref_w[i] = wheels.body_velocity(c_left[i], c_right[i], g)
    np.testing.assert_allclose(ref_left, py_left, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(ref_right, py_right, rtol=1e-12, atol=1e-12)
    assert_close(c_left, ref_left, terms, "omega_left")
    assert_close(c_right, ref_right, terms, "omega_right")
    wheel_terms = r * (np.abs(c_left) + np.abs(c_right))
    assert_close(c_u, ref_u, wheel_terms, "u from wheels")
    assert_close(c_w, ref_w, wheel_terms / d, "w from wheels")
    # and the round trip gives the body velocity back
    assert_close(c_u, u, wheel_terms, "u round trip")
    assert_close(c_w, w, wheel_terms / d, "w round trip")


def test_pd_step_matches_python(lib: ctypes.CDLL) -> None:
    rng = np.random.default_rng(2)
    kff, kp, kd = f32(rng, 0.0, 0.05), f32(rng, 0.0, 0.05), f32(rng, 0.0, 0.002)
    dt = np.where(rng.random(N) < 0.5, 0.1, 0.01).astype(np.float32).astype(np.float64)
    target, measured = f32(rng, -30.0, 30.0), f32(rng, -30.0, 30.0)
    e_prev = f32(rng, -30.0, 30.0)
    primed = rng.random(N) < 0.7
    c_duty, c_eprev, c_primed = np.empty(N), np.empty(N), np.empty(N, dtype=bool)
    py_duty, py_eprev = np.empty(N), np.empty(N)
    for i in range(N):
        state = PdState(e_prev[i], bool(primed[i]))
        gains = PdGains(kff[i], kp[i], kd[i], dt[i])
        c_duty[i] = lib.wmr_pd_step(ctypes.byref(state), ctypes.byref(gains), target[i], measured[i])
        c_eprev[i], c_primed[i] = state.e_prev, state.primed
        duty, new = wheels.pd_step(
            wheels.PDState(np.array(e_prev[i]), np.array(primed[i])),
            wheels.PDGains(kff[i], kp[i], kd[i], dt[i]),
            target[i], measured[i],
        )
        py_duty[i], py_eprev[i] = duty, new.e_prev
    e = target - measured
    terms = np.abs(kff * target) + np.abs(kp * e) + np.abs(kd * (e - np.where(primed, e_prev, e)) / dt)
    assert_close(c_duty, py_duty, terms, "duty")
    assert_close(c_eprev, py_eprev, np.abs(target) + np.abs(measured), "e_prev")
    assert c_primed.all()
    # The draws must exercise both the clamp and the linear region.
    assert 0.1 < np.mean(np.abs(py_duty) == 1.0) < 0.9


def test_count_delta_matches_python(lib: ctypes.CDLL) -> None:
    rng = np.random.default_rng(3)
    before = rng.integers(0, 2**32, N, dtype=np.uint64)
    now = rng.integers(0, 2**32, N, dtype=np.uint64)
    edge = np.array([0, 1, 2**31 - 1, 2**31, 2**31 + 1, 2**32 - 1], dtype=np.uint64)
    before = np.concatenate([before, np.zeros(6, dtype=np.uint64), edge])
    now = np.concatenate([now, edge, np.zeros(6, dtype=np.uint64)])
    c = np.array([lib.wmr_count_delta(int(a), int(b)) for a, b in zip(now, before)])
    py = wheels.count_delta(now, before)
    np.testing.assert_array_equal(c, py)
    assert c.min() == -(2**31) and c.max() == 2**31 - 1


def test_odometry_matches_python(lib: ctypes.CDLL) -> None:
    rng = np.random.default_rng(4)
    x, y = f32(rng, -10.0, 10.0), f32(rng, -10.0, 10.0)
    psi = f32(rng, -np.pi, np.pi)
    cpr = np.where(rng.random(N) < 0.5, 1320.0, 700.0)
    r, d = f32(rng, 0.02, 0.1), f32(rng, 0.15, 0.5)
    prev_l = rng.integers(0, 2**32, N, dtype=np.uint64)
    prev_r = rng.integers(0, 2**32, N, dtype=np.uint64)
    prev_l[: N // 10] = 2**32 - rng.integers(1, 500, N // 10)  # about to wrap
    dl = rng.integers(-800, 801, N)
    dr = rng.integers(-800, 801, N)
    now_l = ((prev_l.astype(np.int64) + dl) % 2**32).astype(np.uint64)
    now_r = ((prev_r.astype(np.int64) + dr) % 2**32).astype(np.uint64)
    dt = 0.1
    out = {k: np.empty(N) for k in ("x", "y", "psi", "u", "w")}
    ref = {k: np.empty(N) for k in ("x", "y", "psi", "u", "w")}
    for i in range(N):
        odo = Odometry(x[i], y[i], psi[i], int(prev_l[i]), int(prev_r[i]))
        cfg = EncoderConfig(Geometry(r[i], d[i]), cpr[i])
        vel = lib.wmr_odometry_update(ctypes.byref(odo), ctypes.byref(cfg), int(now_l[i]), int(now_r[i]), dt)
        out["x"][i], out["y"][i], out["psi"][i] = odo.x_c, odo.y_c, odo.psi
        out["u"][i], out["w"][i] = vel.u, vel.w
        assert (odo.counts_left, odo.counts_right) == (int(now_l[i]), int(now_r[i]))
        state = wheels.OdometryState.start(x[i], y[i], psi[i], prev_l[i], prev_r[i])
        config = wheels.EncoderConfig(wheels.WheelGeometry(r[i], d[i]), cpr[i])
        new, u_meas, w_meas = wheels.odometry_step(state, config, now_l[i], now_r[i], np.float32(dt))
        ref["x"][i], ref["y"][i], ref["psi"][i] = new.x_c, new.y_c, new.psi
        ref["u"][i], ref["w"][i] = u_meas, w_meas
    per_count = 2 * np.pi * r / cpr
    ds_scale = per_count * (np.abs(dl) + np.abs(dr))
    assert_close(out["x"], ref["x"], np.abs(x) + ds_scale, "x")
    assert_close(out["y"], ref["y"], np.abs(y) + ds_scale, "y")
    assert np.all(angle_diff(out["psi"], ref["psi"]) <= RTOL * (np.pi + ds_scale / d))
    assert np.all((out["psi"] > -np.pi - 1e-6) & (out["psi"] <= np.pi + 1e-6))
    assert_close(out["u"], ref["u"], ds_scale / dt, "u_meas")
    assert_close(out["w"], ref["w"], ds_scale / d / dt, "w_meas")


def kinematic_formula(x_e, y_e, psi, x_ref_dot, y_ref_dot, kx, ky, lx, ly, a):  # type: ignore[no-untyped-def]
    """eq. 41 as docs/conventions.md writes it, in float64."""
    px = x_ref_dot + lx * np.tanh(kx / lx * x_e)
    py = y_ref_dot + ly * np.tanh(ky / ly * y_e)
    return np.cos(psi) * px + np.sin(psi) * py, (-np.sin(psi) * px + np.cos(psi) * py) / a


def kinematic_inputs(seed: int) -> tuple[np.ndarray, ...]:
    rng = np.random.default_rng(seed)
    return (
        f32(rng, -3.0, 3.0), f32(rng, -3.0, 3.0), f32(rng, -np.pi, np.pi),
        f32(rng, -1.5, 1.5), f32(rng, -1.5, 1.5),
        f32(rng, 0.05, 5.0), f32(rng, 0.05, 5.0), f32(rng, 0.05, 2.0), f32(rng, 0.05, 2.0),
        f32(rng, 0.05, 0.5),
    )


def c_kinematic(lib: ctypes.CDLL, args: tuple[np.ndarray, ...]) -> tuple[np.ndarray, np.ndarray]:
    x_e, y_e, psi, x_ref_dot, y_ref_dot, kx, ky, lx, ly, a = args
    cu, cw = np.empty(N), np.empty(N)
    for i in range(N):
        g = KinGains(kx[i], ky[i], lx[i], ly[i])
        c = lib.wmr_kinematic_law(x_e[i], y_e[i], psi[i], x_ref_dot[i], y_ref_dot[i], ctypes.byref(g), a[i])
        cu[i], cw[i] = c.u, c.w
    return cu, cw


def kinematic_scale(args: tuple[np.ndarray, ...]) -> tuple[np.ndarray, np.ndarray]:
    _, _, _, x_ref_dot, y_ref_dot, _, _, lx, ly, a = args
    terms = np.abs(x_ref_dot) + lx + np.abs(y_ref_dot) + ly
    return terms, terms / a


def test_kinematic_law_matches_formula(lib: ctypes.CDLL) -> None:
    args = kinematic_inputs(5)
    cu, cw = c_kinematic(lib, args)
    pu, pw = kinematic_formula(*args)
    su, sw = kinematic_scale(args)
    assert_close(cu, pu, su, "u")
    assert_close(cw, pw, sw, "w")
    # both the linear and the saturated parts of tanh are exercised
    x_e, _, _, _, _, kx, _, lx, _, _ = args
    assert np.mean(np.abs(kx / lx * x_e) > 3) > 0.1 and np.mean(np.abs(kx / lx * x_e) < 0.3) > 0.02


def test_kinematic_law_matches_python_reference(lib: ctypes.CDLL) -> None:
    from wmrfil.control_law import kinematic_law

    args = kinematic_inputs(6)
    cu, cw = c_kinematic(lib, args)
    pu, pw = kinematic_law(*args)
    su, sw = kinematic_scale(args)
    assert_close(cu, np.asarray(pu, dtype=np.float64), su, "u")
    assert_close(cw, np.asarray(pw, dtype=np.float64), sw, "w")


def c_path(lib: ctypes.CDLL, kind: str, t: np.ndarray, slope: float = 1.0) -> dict[str, np.ndarray]:
    path = Path(PATH_KINDS[kind], slope)
    fields = ("x", "y", "x_dot", "y_dot", "x_ddot", "y_ddot", "psi")
    out = {f: np.empty(len(t)) for f in fields}
    for i, ti in enumerate(t):
        p = lib.wmr_path_eval(ctypes.byref(path), float(ti))
        for f in fields:
            out[f][i] = getattr(p, f)
    return out


@pytest.mark.parametrize("kind", ["circle", "lemniscate", "line", "step"])
def test_paths_agree_with_their_finite_differences(lib: ctypes.CDLL, kind: str) -> None:
    rng = np.random.default_rng(7)
    if kind == "step":  # away from the jumps at 35 s and 65 s
        t = np.concatenate([rng.uniform(0.5, 34.5, 300), rng.uniform(35.5, 64.5, 300), rng.uniform(65.5, 90, 300)])
    else:
        t = rng.uniform(0.0, 90.0, 900)
    t = t.astype(np.float32).astype(np.float64)
    h = 1.0 / 64  # a power of two: t +- h stays exact in float32 for t < 2^17 h
    mid, lo, hi = c_path(lib, kind, t), c_path(lib, kind, t - h), c_path(lib, kind, t + h)
    for pos, vel, acc in (("x", "x_dot", "x_ddot"), ("y", "y_dot", "y_ddot")):
        fd_vel = (hi[pos] - lo[pos]) / (2 * h)
        fd_acc = (hi[vel] - lo[vel]) / (2 * h)
        # truncation h^2/6 |f'''| (|f'''| <= 8 for the lemniscate) plus float32 rounding / h
        np.testing.assert_allclose(mid[vel], fd_vel, atol=2e-3, err_msg=f"{kind} {vel}")
        np.testing.assert_allclose(mid[acc], fd_acc, atol=2e-3, err_msg=f"{kind} {acc}")
    assert np.all(angle_diff(mid["psi"], np.arctan2(mid["y_dot"], mid["x_dot"])) < 1e-6)


def test_paths_match_the_paper_formulas(lib: ctypes.CDLL) -> None:
    t = np.linspace(0.0, 90.0, 901).astype(np.float32).astype(np.float64)
    expected = {
        "circle": (np.cos(t), np.sin(t)),
        "lemniscate": (np.sin(t) * np.cos(t), 0.5 * np.cos(t) - 0.5),
        "line": (t, t),
        "step": (t, np.where(t < 35, 0.0, np.where(t < 65, 1.0, -1.0))),
    }
    for kind, (ex, ey) in expected.items():
        p = c_path(lib, kind, t)
        # sin/cos of float32 t: the argument itself carries ulp(t) ~ 4e-6 at t = 90
        np.testing.assert_allclose(p["x"], ex, rtol=1e-5, atol=1e-5, err_msg=kind)
        np.testing.assert_allclose(p["y"], ey, rtol=1e-5, atol=1e-5, err_msg=kind)
    step = c_path(lib, "step", np.array([35.0, 65.0]))
    assert list(step["y_dot"]) == [0.0, 0.0] and list(step["y_ddot"]) == [0.0, 0.0]
    line = c_path(lib, "line", np.array([2.0]), slope=-0.5)
    assert line["y"][0] == -1.0 and line["y_dot"][0] == -0.5


def test_limiter_matches_python_reference(lib: ctypes.CDLL) -> None:
    from wmrfil.control_law import limit_command
    from wmrfil.model import Limits as PyLimits

    rng = np.random.default_rng(8)
    u, w = f32(rng, -3.0, 3.0), f32(rng, -3.0, 3.0)
    u_prev, w_prev = f32(rng, -1.0, 1.0), f32(rng, -1.0, 1.0)
    u_max, w_max = f32(rng, 0.1, 2.0), f32(rng, 0.1, 2.0)
    du_max = np.where(rng.random(N) < 0.3, np.inf, f32(rng, 0.1, 5.0))
    dw_max = np.where(rng.random(N) < 0.3, np.inf, f32(rng, 0.1, 5.0))
    dt = 0.1
    cu, cw, pu, pw = (np.empty(N) for _ in range(4))
    for i in range(N):
        limiter = Limiter(BodyVel(u_prev[i], w_prev[i]))
        limits = Limits(u_max[i], w_max[i], du_max[i], dw_max[i])
        out = lib.wmr_limit_command(ctypes.byref(limiter), ctypes.byref(limits), BodyVel(u[i], w[i]), dt)
        cu[i], cw[i] = out.u, out.w
        assert (limiter.previous.u, limiter.previous.w) == (out.u, out.w)
        ru, rw = limit_command(
            u[i], w[i], u_prev[i], w_prev[i], PyLimits(u_max[i], w_max[i], du_max[i], dw_max[i]),
            float(np.float32(dt)),
        )
        pu[i], pw[i] = ru, rw
    assert_close(cu, pu, np.abs(u_prev) + u_max, "u")
    assert_close(cw, pw, np.abs(w_prev) + w_max, "w")
    # speed clamps, acceleration clamps and pass-through all occur
    assert np.mean(np.abs(pu) == u_max) > 0.05 and np.mean(pu == u) > 0.01
    assert np.mean(np.isclose(np.abs(pu - u_prev), du_max * dt)) > 0.05
