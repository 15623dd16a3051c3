"""ProposedOptions.exact_feedforward: why the paper-configuration controller leaves 1.6 cm on the
circle and what the option does about it (docs/model.md, "Tracking accuracy")."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from wmrfil.controllers.mrac import MracDesign, MracGains, MracState
from wmrfil.controllers.proposed import ProposedController, ProposedOptions
from wmrfil.experiments import Scenario
from wmrfil.model import PlantKind
from wmrfil.protocol.messages import CONTROL_PERIOD_S
from wmrfil.sim import SimConfig, simulate
from wmrfil.trajectories import Circle

TS = CONTROL_PERIOD_S  # the paper's Ts, the firmware's control period


def steady_model_offset(k: float, exact: bool) -> complex:
    """The reference model run with the robot exactly on the circle (h = h_ref, no adaptation):
    its offset h_m - h_ref at the last tick, as a complex number in the path's rotating frame."""
    circle = Circle()
    design = MracDesign.from_gains(MracGains(lqr_q=(k * k, k * k), gamma_w=0.0, gamma_r=0.0))
    state = MracState.zeros(1)
    t = np.arange(301) * TS
    ref = circle.sample(t)
    h_ref = np.stack([ref.x_ref, ref.y_ref], axis=-1)
    r = np.stack([ref.x_ref_dot, ref.y_ref_dot], axis=-1)
    for i in range(len(t) - 1):
        state.step(h_ref[i:i + 1], h_ref[i:i + 1], r[i:i + 1], np.zeros((1, 2)), design, TS, exact_feedforward=exact)
    o = (state.offset if exact else state.h_m - h_ref[-1:])[0]
    return complex(o[0], o[1]) * np.exp(-1j * circle.rate * t[-1])


@pytest.mark.parametrize("k", [2.0, 8.0])
def test_euler_reference_model_sits_off_the_path_by_the_derived_amount(k: float) -> None:
    # o[k+1] = (1 - K Ts) o[k] + Ts r[k] - (h_ref[k+1] - h_ref[k]) on h_ref = R e^{i W t} has the steady
    # solution o = c e^{i W t_k}, c = R (1 + i W Ts - e^{i W Ts}) / (e^{i W Ts} - 1 + K Ts)
    rho = np.exp(1j * Circle().rate * TS)
    expected = Circle().radius * (1 + 1j * Circle().rate * TS - rho) / (rho - 1 + k * TS)
    assert steady_model_offset(k, exact=False) == pytest.approx(expected, rel=1e-6)
    assert abs(expected) > 6e-3  # 22.8 mm at K = 2, 6.2 mm at K = 8: what the MRAC then teaches the robot
    assert abs(steady_model_offset(k, exact=True)) < 1e-12


def last_10s_rms(options: ProposedOptions, plant: PlantKind) -> float:
    scenario = Scenario(plant=plant)
    nominal = scenario.nominal_robot()
    config = SimConfig(trajectory=Circle(), robot=scenario.true_robot(), nominal=nominal, plant=plant,
                       robot_file=scenario.robot_file() if plant is PlantKind.EMULATED else None)
    sim = simulate(config, ProposedController(nominal.a, nominal.limits, options=options))
    err, t = sim.distance_error()[:-1, 0], sim.t[:-1]
    return float(np.sqrt(np.mean(err[t > t[-1] - 10.0 + 1e-9] ** 2)))


def test_exact_feedforward_brings_the_circle_under_a_centimetre() -> None:
    paper = ProposedOptions.paper()
    exact = dataclasses.replace(paper, exact_feedforward=True)
    # the ideal plant does exactly what it is told: all that is left is the controller's own
    assert last_10s_rms(paper, PlantKind.KINEMATIC) > 0.015
    assert last_10s_rms(exact, PlantKind.KINEMATIC) < 0.0075
    # the emulated robot (what `track` runs, minus the C and the link): issue 11's 1 cm
    assert last_10s_rms(paper, PlantKind.EMULATED) > 0.015
    assert last_10s_rms(exact, PlantKind.EMULATED) < 0.0075
    assert ProposedOptions().exact_feedforward and not paper.exact_feedforward
