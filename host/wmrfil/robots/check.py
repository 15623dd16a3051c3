"""A robot file against a firmware and a gain model: what `track`, `teleop` and `emulate` check.

The firmware's parameters that describe the robot (geometry, encoder, limits, wheel loop) must be
the robot file's; on a real robot a mismatch is reported, never silently used. An emulated robot
is the firmware exported for the robot file, so it is configured from it (PARAM_SET).
"""
from __future__ import annotations

import json
import struct
from pathlib import Path

from ..link import Link
from ..params import get_param, set_param
from . import Robot


def _f32(value: float) -> float:
    return float(struct.unpack("<f", struct.pack("<f", value))[0])


def firmware_mismatches(link: Link, robot: Robot) -> list[str]:
    """One 'name: firmware X, robot file Y' line per robot parameter the firmware holds differently."""
    out = []
    for name, wanted in robot.firmware_params().items():
        held = get_param(link, name).value
        if abs(held - _f32(wanted)) > 1e-6 * max(1.0, abs(wanted)):
            out.append(f"{name}: firmware {held:.6g}, robot file {wanted:.6g}")
    return out


def configure_firmware(link: Link, robot: Robot) -> int:
    """Set every robot parameter the firmware holds differently; returns how many were set."""
    changed = 0
    for name, wanted in robot.firmware_params().items():
        if abs(get_param(link, name).value - _f32(wanted)) > 1e-6 * max(1.0, abs(wanted)):
            set_param(link, name, wanted)
            changed += 1
    return changed


def mismatch_warning(link: Link, robot: Robot) -> str | None:
    bad = firmware_mismatches(link, robot)
    if not bad:
        return None
    return (f"warning: the robot's firmware parameters differ from robot '{robot.name}' ({robot.source}): "
            + "; ".join(bad) + " (export --robot and reflash, or host-tool params set)")


def model_robot(model: Path) -> str | None:
    """The robot a gain model was trained for (its metadata, MODEL.json beside MODEL.onnx): the
    `robot` record train.py writes, or, in metadata written before that record existed (the
    khepera3 and pioneer3dx networks), the robot its training situations were drawn around."""
    meta = model.with_suffix(".json")
    try:
        data = json.loads(meta.read_text())
    except (OSError, ValueError):
        return None
    if not isinstance(data, dict):
        return None
    robot, situations = data.get("robot"), data.get("situations")
    if isinstance(robot, dict) and isinstance(robot.get("name"), str):
        return robot["name"]
    if isinstance(situations, dict) and isinstance(situations.get("robot"), str):
        return situations["robot"]
    return None


def model_warning(model: Path, robot: Robot) -> str | None:
    trained = model_robot(model)
    if trained == robot.name:
        return None
    said = f"robot '{trained}'" if trained else "an unnamed robot"
    return (f"warning: the gain model {model.name} was trained for {said}, not '{robot.name}' "
            f"(host-tool train --robot {robot.name}, then export)")
