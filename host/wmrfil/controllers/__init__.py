"""Tracking controllers by name; each module holds one controller and its documented tuning."""
from __future__ import annotations

import json
from dataclasses import replace

from ..errors import InputError
from ..model import RobotParams
from .adaptive_dynamic import AdaptiveDynamicController, AdaptiveDynamicGains
from .base import Command, Controller, Observation
from .kinematic import KinematicController, KinematicGains
from .pid import PidController, PidGains
from .mrac import MracGains
from .proposed import (ProposedController, ProposedOptions, Saturation, load_gain_model, robot_model_dir,
                       robot_model_path)

BASELINES = ("pid", "kinematic", "adaptive")
CONTROLLER_NAMES = (*BASELINES, "proposed", "proposed-paper")
BASELINE_FILE = "baselines.json"
MRAC_FILE = "mrac.json"  # the improved controller's MRAC tuning per robot (tools/tune_mrac.py --improved)

# The ablation of the improved controller (docs/controller.md, examples/sweep/ablation.toml): each
# name is `proposed` with one of its deviations from the paper turned back. Not in "all".
ABLATIONS: dict[str, str] = {
    "proposed-no-dead-zone": "dead zone 0 (adapt at any error)",
    "proposed-no-law-hedge": "reference model not hedged by the law's tanh cut",
    "proposed-no-exact-ff": "Euler feed-forward of the reference model (the paper's)",
    "proposed-lx-paper": "lx = ly = 0.1 m/s (the paper's saturation), the robot's own network",
    "proposed-scale-1": "lx = ly = min(u_max, a w_max) (saturation scale 1 instead of 3)",
    "proposed-shared-net": "the committed table2 network (lx 0.1) on every robot",
    "proposed-paper-mrac": "the paper's MRAC gains (K_lqr 2, gamma 5, dead zone 2 cm), not the robot's tuning",
    "proposed-no-mrac": "no MRAC at all: the robot's network and eq. 41 alone",
}
SWEEP_CONTROLLER_NAMES = (*CONTROLLER_NAMES, *ABLATIONS)


def baseline_tuning(robot_name: str) -> tuple[KinematicGains, AdaptiveDynamicGains]:
    """The baselines' gains for one robot: those tools/tune_baselines.py --robot R --write found for it
    (models/R/baselines.json, the same search as for table2), else the documented defaults."""
    path = robot_model_dir(robot_name) / BASELINE_FILE
    if robot_name == "table2" or not path.exists():
        return KinematicGains(), AdaptiveDynamicGains()
    tuned = json.loads(path.read_text())
    return KinematicGains(**tuned["kinematic"]), AdaptiveDynamicGains(**tuned["adaptive"])


def improved_tuning(robot_name: str) -> tuple[MracGains, float]:
    """The improved controller's MRAC gains and dead zone for one robot: models/R/mrac.json
    (tools/tune_mrac.py --improved --robot R --write, the baselines' search effort), else the
    paper's MRAC gains and the 2 cm dead zone."""
    path = robot_model_dir(robot_name) / MRAC_FILE
    if not path.exists():
        return MracGains(), ProposedOptions().dead_zone_m
    tuned = json.loads(path.read_text())
    k = float(tuned["k_lqr"])
    return MracGains(lqr_q=(k * k, k * k), gamma_w=float(tuned["gamma"]), gamma_r=float(tuned["gamma"])), \
        float(tuned["dead_zone_m"])


def make_improved(nominal: RobotParams, variant: str = "proposed") -> ProposedController:
    """`proposed` (variant "proposed") or one of its ABLATIONS, told the nominal robot."""
    mrac, dead_zone = improved_tuning(nominal.name)
    options = ProposedOptions(dead_zone_m=dead_zone)
    model = robot_model_path(nominal.name)
    use_mrac = True
    if variant == "proposed-no-dead-zone":
        options = replace(options, dead_zone_m=0.0)
    elif variant == "proposed-no-law-hedge":
        options = replace(options, law_hedge=False)
    elif variant == "proposed-no-exact-ff":
        options = replace(options, exact_feedforward=False)
    elif variant == "proposed-lx-paper":
        options = replace(options, saturation=Saturation.PAPER)
    elif variant == "proposed-scale-1":
        options = replace(options, saturation_scale=1.0)
    elif variant == "proposed-shared-net":
        model = robot_model_path("custom")  # a robot without a folder: the committed network
    elif variant == "proposed-paper-mrac":
        mrac, options = MracGains(), replace(options, dead_zone_m=ProposedOptions().dead_zone_m)
    elif variant == "proposed-no-mrac":
        use_mrac = False
    elif variant != "proposed":
        raise InputError(f"unknown controller '{variant}'")
    return ProposedController(nominal.a, nominal.limits, load_gain_model(model), mrac=mrac, use_mrac=use_mrac,
                              options=options)


def make_controller(name: str, nominal: RobotParams) -> Controller:
    """A fresh controller told the nominal robot (not the true, disturbed one)."""
    if name == "pid":
        return PidController(nominal.a, nominal.limits)
    if name == "kinematic":
        return KinematicController(nominal.a, baseline_tuning(nominal.name)[0])
    if name == "adaptive":
        kinematic, adaptive = baseline_tuning(nominal.name)
        return AdaptiveDynamicController(nominal.a, nominal.alpha, nominal.limits, kinematic, adaptive)
    if name == "proposed" or name in ABLATIONS:  # the robot's own network (models/<robot>/), the improved options
        return make_improved(nominal, name)
    if name == "proposed-paper":  # the paper's configuration: the committed table2 network, lx = 0.1
        return ProposedController(nominal.a, nominal.limits, options=ProposedOptions.paper())
    raise InputError(f"unknown controller '{name}' (known: {', '.join(CONTROLLER_NAMES)}, or all)")


__all__ = ["ABLATIONS", "AdaptiveDynamicController", "AdaptiveDynamicGains", "BASELINES", "CONTROLLER_NAMES", "Command",
           "Controller", "KinematicController", "KinematicGains", "Observation", "PidController", "PidGains",
           "ProposedController", "ProposedOptions", "make_controller"]
