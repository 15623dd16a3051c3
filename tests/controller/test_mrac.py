"""The MRAC (controllers/mrac.py) on its design model and on the robot.

Design model (docs/controller.md): the point h, seen through J(psi)^-1, is an integrator of the
commanded world velocity; a matched constant parameter error is an unknown gain lam on it
(a tyre radius error scales u and w alike): h' = lam (r - K z + u_a), z = h - h_ref, r = h_ref'.
The ideal gains beta1* = K + A_m / lam, beta2* = (1 / lam - 1) I make it follow the reference model.
"""
from __future__ import annotations

import numpy as np
import pytest

from wmrfil.controllers.mrac import MracDesign, MracGains, MracState, Modification
from wmrfil.controllers.proposed import ProposedController
from wmrfil.disturbances import Disturbance
from wmrfil.model import robot_by_name
from wmrfil.sim import SimConfig, simulate
from wmrfil.trajectories import Circle

K_BASE = 0.5  # the linear baseline feedback u_f = -K z (eq. 26) of the design model


def run_design_model(gains: MracGains, lam: float, duration: float, dt: float, ts: float | None = None,
                     z0: tuple[float, float] = (0.5, -0.3)) -> dict[str, np.ndarray]:
    """Integrate the design model with step dt; the MRAC updates every ts (default dt)."""
    design = MracDesign.from_gains(gains)
    ts = ts or dt
    hold = int(round(ts / dt))
    path = Circle()
    state = MracState.zeros(1)
    h = np.array([[1.0 + z0[0], z0[1]]])
    beta1_star = K_BASE * np.eye(2) + design.a_m / lam
    beta2_star = (1.0 / lam - 1.0) * np.eye(2)
    steps = int(round(duration / dt))
    errors, lyap, betas = [], [], []
    nu = np.zeros((1, 2))
    for i in range(steps):
        t = i * dt
        ref = path.sample(t)
        h_ref = np.array([[float(ref.x_ref), float(ref.y_ref)]])
        r = np.array([[float(ref.x_ref_dot), float(ref.y_ref_dot)]])
        if i % hold == 0:
            z = h - h_ref
            u_a = state.adaptive_term(z, r)
            e = state.step(h, h_ref, r, np.zeros((1, 2)), design, ts)
            nu = r - K_BASE * z + u_a
            errors.append(float(np.linalg.norm(e)))
            lyap.append(float(state.lyapunov(e, design, beta1_star[None], beta2_star[None])[0]))
            betas.append(np.concatenate([state.beta1.ravel(), state.beta2.ravel()]))
        h = h + dt * lam * nu
    return {"e": np.array(errors), "V": np.array(lyap), "beta": np.array(betas),
            "beta1_star": beta1_star, "beta2_star": beta2_star}


def test_design_solves_lqr_and_lyapunov() -> None:
    design = MracDesign.from_gains(MracGains(lqr_q=(1.0, 4.0), lqr_r=(1.0, 1.0), lyap_q=(1.0, 2.0)))
    np.testing.assert_allclose(design.k_lqr, np.diag([1.0, 2.0]), atol=1e-9)  # sqrt(q / r) for an integrator
    np.testing.assert_allclose(design.a_m.T @ design.p + design.p @ design.a_m, -np.diag([1.0, 2.0]), atol=1e-9)
    assert np.all(np.linalg.eigvalsh(design.p) > 0)
    design.check_discrete_stability(0.1)
    with pytest.raises(ValueError, match="unstable"):
        MracDesign.from_gains(MracGains(lqr_q=(900.0, 900.0))).check_discrete_stability(0.1)


@pytest.mark.parametrize("modification, bound", [("off", 1e-3), ("projection", 1e-3), ("sigma", 0.06)])
def test_matched_gain_error_converges_to_reference_model(modification: str, bound: float) -> None:
    """lam = 0.6 (40 % slower robot), default gains: max |e| to the reference model over the last
    20 s of 180 s below 1 mm with the pure law or projection (measured 0.03 mm); sigma-modification
    (sigma = 0.02) leaks beta away from beta*, leaving a bias (measured 4.3 cm), so 6 cm for it."""
    run = run_design_model(MracGains(modification=modification), lam=0.6, duration=180.0, dt=0.1)
    tail = run["e"][-200:]
    assert tail.max() < bound, f"max |e| over the last 20 s = {tail.max():.4f} m"
    assert run["e"].max() > 0.02  # the mismatch did show, so the test is not vacuous


def test_without_adaptation_the_mismatch_stays() -> None:
    run = run_design_model(MracGains(gamma_w=0.0, gamma_r=0.0), lam=0.6, duration=120.0, dt=0.1)
    assert run["e"][-200:].max() > 0.1


def test_lyapunov_function_does_not_increase_along_a_nominal_run() -> None:
    """Eq. 35 with the rates, the pure law of eq. 32-33 (no modification, no normalisation), K_lqr = 1, lam = 1,
    robot 0.58 m off the path: V(0) = 0.125 (beta starts at 0, beta1* = K + A_m = -0.5 I).

    With the update every 1 ms and every 0.1 s (the firmware's Euler step), V never rises by more
    than 1e-9 V(0) (measured: it falls every step) and ends at least 10 % lower.
    """
    gains = MracGains(lqr_q=(1.0, 1.0), modification=Modification.OFF, normalise=False, gamma_w=2.0, gamma_r=2.0)
    for ts in (1e-3, 0.1):
        v = run_design_model(gains, lam=1.0, duration=20.0, dt=1e-3, ts=ts)["V"]
        assert v[0] == pytest.approx(0.125)
        assert np.diff(v).max() <= 1e-9 * v[0], f"V rose by {np.diff(v).max():.3e} at Ts = {ts}"
        assert v[-1] < 0.9 * v[0]


def _noisy_beta_norms(modification: str) -> np.ndarray:
    robot = robot_by_name("table2")
    controller = ProposedController(robot.a, robot.limits, mrac=MracGains(modification=modification))
    sim = simulate(SimConfig(trajectory=Circle(), robot=robot, disturbance=Disturbance(noise_sigma=0.05),
                             duration=300.0, seed=3), controller)
    return sim.diagnostics["beta_norm"][:, 0]


def test_noisy_300s_run_bounded_with_sigma_modification_and_drifts_without() -> None:
    """Noise of 5 cm on x, y: E[n n^T] enters beta1' = -gamma P e z^T as a steady bias, so the pure
    law drifts (measured: |beta| 0.81, 1.04, 1.28 at 100, 200, 300 s); sigma holds it (0.29, 0.27, 0.27)."""
    with_sigma = _noisy_beta_norms("sigma")
    without = _noisy_beta_norms("off")
    at = lambda b, s: float(b[int(s * 10) - 1])  # noqa: E731
    assert at(with_sigma, 300) < 0.5 and abs(at(with_sigma, 300) - at(with_sigma, 100)) < 0.1
    assert at(without, 300) > at(without, 100) + 0.3 and at(without, 300) > 3.0 * at(with_sigma, 300)
    assert at(without, 300) > at(without, 200) > at(without, 100)


def test_projection_keeps_every_entry_in_the_box() -> None:
    gains = MracGains(modification="projection", beta_max=0.2, gamma_w=50.0, gamma_r=50.0)
    run = run_design_model(gains, lam=0.3, duration=30.0, dt=0.1)
    assert np.abs(run["beta"]).max() <= 0.2 + 1e-12
    assert np.isclose(np.abs(run["beta"]).max(), 0.2)


def test_constants_for_the_firmware() -> None:
    c = MracDesign.from_gains().constants(0.1)
    assert np.allclose(c["a_m"], -2 * np.eye(2)) and c["modification"] == 1  # protocol: 1 = sigma
    assert np.allclose(c["p"], np.eye(2) / 4) and c["gamma_w"] == c["gamma_r"] == 5.0
