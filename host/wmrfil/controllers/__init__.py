"""Tracking controllers by name; each module holds one controller and its documented tuning."""
from __future__ import annotations

from ..errors import InputError
from ..model import RobotParams
from .adaptive_dynamic import AdaptiveDynamicController, AdaptiveDynamicGains
from .base import Command, Controller, Observation
from .kinematic import KinematicController, KinematicGains
from .pid import PidController, PidGains
from .proposed import ProposedController

BASELINES = ("pid", "kinematic", "adaptive")
CONTROLLER_NAMES = (*BASELINES, "proposed")


def make_controller(name: str, nominal: RobotParams) -> Controller:
    """A fresh controller told the nominal robot (not the true, disturbed one)."""
    if name == "pid":
        return PidController(nominal.a, nominal.limits)
    if name == "kinematic":
        return KinematicController(nominal.a)
    if name == "adaptive":
        return AdaptiveDynamicController(nominal.a, nominal.alpha, nominal.limits, KinematicGains())
    if name == "proposed":  # the committed gain model, models/gain_mlp.onnx
        return ProposedController(nominal.a, nominal.limits)
    raise InputError(f"unknown controller '{name}' (known: {', '.join(CONTROLLER_NAMES)}, or all)")


__all__ = ["AdaptiveDynamicController", "AdaptiveDynamicGains", "BASELINES", "CONTROLLER_NAMES", "Command",
           "Controller", "KinematicController", "KinematicGains", "Observation", "PidController", "PidGains",
           "ProposedController", "make_controller"]
