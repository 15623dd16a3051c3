"""The improved controller's options (issue 18): each against an independent truth."""
from __future__ import annotations

import numpy as np
import pytest

from wmrfil.cli import main
from wmrfil.controllers import make_controller
from wmrfil.controllers.mrac import MracDesign, MracState
from wmrfil.controllers.proposed import (FixedGains, ProposedController, ProposedOptions,
                                         robot_model_path, saturation_from_limits)
from wmrfil.model import Limits, PlantKind, robot_by_name
from wmrfil.resources import model_path
from wmrfil.sim import SimConfig, simulate
from wmrfil.trajectories import Circle, Line


def test_saturation_from_limits_is_the_smaller_of_u_max_and_a_w_max() -> None:
    assert saturation_from_limits(0.2, Limits(1.75, 1.75)) == pytest.approx(0.35, abs=1e-12)
    assert saturation_from_limits(0.2, Limits(0.3, 5.0)) == pytest.approx(0.3, abs=1e-12)
    assert saturation_from_limits(0.1, Limits(1.0, 2.0), scale=2.0) == pytest.approx(0.4, abs=1e-12)
    robot = robot_by_name("pioneer3dx")
    improved = ProposedController(robot.a, robot.limits, FixedGains(2, 2), options=ProposedOptions())
    paper = ProposedController(robot.a, robot.limits, FixedGains(2, 2))
    assert (improved.lx, improved.ly, paper.lx) == (pytest.approx(3 * robot.a * robot.limits.w_max),
                                                  pytest.approx(3 * robot.a * robot.limits.w_max), 0.1)


def test_proposed_paper_is_todays_controller_command_for_command() -> None:
    robot = robot_by_name("table2")
    config = SimConfig(trajectory=Line(), robot=robot, duration=5.0)
    today = simulate(config, ProposedController(robot.a, robot.limits))
    named = simulate(config, make_controller("proposed-paper", robot))
    np.testing.assert_array_equal(today.commands, named.commands)


def _final_beta(options: ProposedOptions, k: float = 2.0) -> tuple[float, float]:
    """|beta| at the end and max |e| on the kinematic plant: a model with no error at all."""
    robot = robot_by_name("pioneer3dx")
    config = SimConfig(trajectory=Circle(), robot=robot, plant=PlantKind.KINEMATIC, duration=20.0,
                       initial_state=(0.6, -0.4, 0.0, 0.0, 0.0))
    sim = simulate(config, ProposedController(robot.a, robot.limits, FixedGains(k, k), options=options))
    return float(sim.diagnostics["beta_norm"][-1, 0]), float(np.max(sim.diagnostics["mrac_error"][:, 0]))


def test_law_hedge_leaves_little_to_adapt_when_the_model_is_right() -> None:
    """Kinematic plant (the robot does exactly what the law asks), 0.72 m off the circle: with the
    law hedge the reference model follows the law's own saturated closed loop, so e is only the
    sampling's residue (the heading turns by up to w_max Ts = 0.175 rad within a period: measured
    4.1 cm) where the paper's linear reference model, which the capped law cannot follow, opens
    0.50 m and adapts beta to 0.21 (hedged: 0.06)."""
    beta_hedged, e_hedged = _final_beta(ProposedOptions(dead_zone_m=0.0))
    beta_paper, e_paper = _final_beta(ProposedOptions.paper())
    assert e_hedged < 0.05 and e_paper > 0.45
    assert beta_hedged < 0.08 and beta_paper > 0.18


def test_dead_zone_stops_the_gradient_but_not_the_leak() -> None:
    design = MracDesign.from_gains()
    state = MracState.zeros(2)
    state.beta1[:] = 0.5
    h = np.array([[1.0, 0.0], [1.0, 0.0]])
    state.step(h, h, np.ones((2, 2)), np.zeros((2, 2)), design, 0.1)  # starts h_m = h
    state.h_m = h - np.array([[0.01, 0.0], [0.05, 0.0]])  # |e| = 1 cm and 5 cm
    before = state.beta1.copy()
    state.step(h, h + 0.3, np.ones((2, 2)), np.zeros((2, 2)), design, 0.1, dead_zone=0.02)
    leak = before[0] * (1 - 0.1 * design.gains.sigma)
    np.testing.assert_allclose(state.beta1[0], leak, atol=1e-15)  # inside: the leak only
    assert np.max(np.abs(state.beta1[1] - before[1] * (1 - 0.1 * design.gains.sigma))) > 1e-4  # outside: adapts


def test_each_robot_gets_its_own_network_and_a_custom_robot_the_committed_one() -> None:
    for name in ("table2", "pioneer3dx", "khepera3"):
        path = robot_model_path(name)
        assert path == model_path().parent / name / "gain_mlp.onnx" and path.exists()
    assert robot_model_path("no-such-robot") == model_path()


def test_train_rejects_an_unknown_robot(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["train", "--robot", "nosuch", "--epochs", "1", "--samples", "5"]) == 2
    err = capsys.readouterr().err
    assert "nosuch" in err and len(err.strip().splitlines()) == 1
