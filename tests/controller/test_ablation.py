"""The improved controller's ablations (controllers.ABLATIONS, examples/sweep/ablation.toml): each is
`proposed` with exactly one deviation turned back, and the sweep accepts them by name."""
from __future__ import annotations

from dataclasses import asdict

import numpy as np
import pytest

from wmrfil.controllers import ABLATIONS, CONTROLLER_NAMES, improved_tuning, make_controller
from wmrfil.control_law import SATURATION
from wmrfil.controllers.proposed import robot_model_path
from wmrfil.model import robot_by_name
from wmrfil.sweep import parse_spec
from wmrfil.errors import InputError

# what each ablation changes: (options field or attribute, the value it takes)
EXPECTED = {
    "proposed-no-dead-zone": {"dead_zone_m": 0.0},
    "proposed-no-law-hedge": {"law_hedge": False},
    "proposed-no-exact-ff": {"exact_feedforward": False},
    "proposed-lx-paper": {"saturation": "paper", "lx": SATURATION},
    "proposed-scale-1": {"saturation_scale": 1.0, "lx": "limits"},
    "proposed-shared-net": {"model": "committed"},
    "proposed-paper-mrac": {"mrac": "paper"},
    "proposed-no-mrac": {"use_mrac": False},
}


def _describe(ctrl) -> dict:  # type: ignore[no-untyped-def]
    opts = asdict(ctrl.options)
    opts["saturation"] = ctrl.options.saturation.value
    return {**opts, "lx": ctrl.lx, "use_mrac": ctrl.use_mrac, "k_lqr": float(ctrl.design.k_lqr[0, 0]),
            "w1": float(np.abs(ctrl.gain_model.w1).sum())}


@pytest.mark.parametrize("robot", ["pioneer3dx", "mini"])
def test_each_ablation_turns_back_one_deviation(robot):
    assert set(EXPECTED) == set(ABLATIONS) and not set(ABLATIONS) & set(CONTROLLER_NAMES)  # not in "all"
    nominal = robot_by_name(robot)
    base = _describe(make_controller("proposed", nominal))
    committed = _describe(make_controller("proposed-paper", nominal))["w1"]
    assert base["w1"] != committed and robot_model_path(robot) != robot_model_path("custom")
    mrac, dead_zone = improved_tuning(robot)
    assert base["dead_zone_m"] == dead_zone
    for name, change in EXPECTED.items():
        got = _describe(make_controller(name, nominal))
        differs = {k for k in base if got[k] != base[k]}
        if "model" in change:
            assert differs == {"w1"} and got["w1"] == committed, name
        elif "mrac" in change:  # the paper's K_lqr 2 and the 2 cm dead zone; equal to proposed if not tuned
            assert got["k_lqr"] == 2.0 and got["dead_zone_m"] == 0.02 and differs <= {"k_lqr", "dead_zone_m"}, name
        else:
            assert differs == set(change), (name, differs)
            assert all(got[k] == v for k, v in change.items() if v != "limits"), name
            if change.get("lx") == "limits":
                assert got["lx"] == pytest.approx(min(nominal.limits.u_max, nominal.a * nominal.limits.w_max)), name


def test_sweep_spec_accepts_the_ablations_and_names_an_unknown_one():
    spec = parse_spec('[paths]\nnames = ["circle"]\n[controllers]\nnames = ["pid", "proposed", '
                      '"proposed-no-dead-zone"]\nproposed = ["proposed", "proposed-no-dead-zone"]\n')
    assert spec.baselines == ("pid",)
    with pytest.raises(InputError, match="unknown controller 'proposed-no-such'"):
        parse_spec('[paths]\nnames = ["circle"]\n[controllers]\nnames = ["pid", "proposed-no-such"]\n')
    with pytest.raises(InputError, match="unknown controller 'proposed-nothing'"):
        make_controller("proposed-nothing", robot_by_name("table2"))
