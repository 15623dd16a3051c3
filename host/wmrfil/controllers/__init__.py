"""Tracking controllers by name; each module holds one controller and its documented tuning."""
from __future__ import annotations

import json

from ..errors import InputError
from ..model import RobotParams
from .adaptive_dynamic import AdaptiveDynamicController, AdaptiveDynamicGains
from .base import Command, Controller, Observation
from .kinematic import KinematicController, KinematicGains
from .pid import PidController, PidGains
from .proposed import ProposedController, ProposedOptions, load_gain_model, robot_model_dir, robot_model_path

BASELINES = ("pid", "kinematic", "adaptive")
CONTROLLER_NAMES = (*BASELINES, "proposed", "proposed-paper")
BASELINE_FILE = "baselines.json"


def baseline_tuning(robot_name: str) -> tuple[KinematicGains, AdaptiveDynamicGains]:
    """The baselines' gains for one robot: those tools/tune_baselines.py --robot R --write found for it
    (models/R/baselines.json, the same search as for table2), else the documented defaults."""
    path = robot_model_dir(robot_name) / BASELINE_FILE
    if robot_name == "table2" or not path.exists():
        return KinematicGains(), AdaptiveDynamicGains()
    tuned = json.loads(path.read_text())
    return KinematicGains(**tuned["kinematic"]), AdaptiveDynamicGains(**tuned["adaptive"])


def make_controller(name: str, nominal: RobotParams) -> Controller:
    """A fresh controller told the nominal robot (not the true, disturbed one)."""
    if name == "pid":
        return PidController(nominal.a, nominal.limits)
    if name == "kinematic":
        return KinematicController(nominal.a, baseline_tuning(nominal.name)[0])
    if name == "adaptive":
        kinematic, adaptive = baseline_tuning(nominal.name)
        return AdaptiveDynamicController(nominal.a, nominal.alpha, nominal.limits, kinematic, adaptive)
    if name == "proposed":  # the robot's own network (models/<robot>/) and the improved options
        return ProposedController(nominal.a, nominal.limits, load_gain_model(robot_model_path(nominal.name)),
                                  options=ProposedOptions())
    if name == "proposed-paper":  # the paper's configuration: the committed table2 network, lx = 0.1
        return ProposedController(nominal.a, nominal.limits, options=ProposedOptions.paper())
    raise InputError(f"unknown controller '{name}' (known: {', '.join(CONTROLLER_NAMES)}, or all)")


__all__ = ["AdaptiveDynamicController", "AdaptiveDynamicGains", "BASELINES", "CONTROLLER_NAMES", "Command",
           "Controller", "KinematicController", "KinematicGains", "Observation", "PidController", "PidGains",
           "ProposedController", "ProposedOptions", "make_controller"]
