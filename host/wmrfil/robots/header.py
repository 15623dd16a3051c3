"""firmware/generated/robot_params.h: the firmware's compiled-in robot parameters, from a robot file.

`host-tool export --robot NAME|FILE` writes it beside gain_mlp.h; the committed one is the default
robot's (tests/robot/test_robot_files.py checks it is current). The firmware applies it over the
protocol's defaults at boot (app/control/app_main.c), the Python twin reads the same header
(fil/reference_firmware.py), and `track`/`teleop` still compare the firmware's values with the
robot file at connect.
"""
from __future__ import annotations

import re
import struct
from pathlib import Path

from ..protocol import PARAMS_BY_NAME, ParamType
from . import Robot, RobotFileError

HEADER_NAME = "robot_params.h"


def _c_float(value: float) -> str:
    f32 = struct.unpack("<f", struct.pack("<f", value))[0]
    return f"{f32!r}f" if "e" in repr(f32) or "." in repr(f32) else f"{f32!r}.0f"


def render_robot_header(robot: Robot) -> str:
    robot.check_firmware_safe()
    params = robot.firmware_params()
    lines = [f"/* Generated from robot file {robot.name} ({robot.source}) by host-tool export --robot;",
             " * do not edit, regenerate. The firmware's compiled-in robot parameters (protocol names),",
             " * applied over protocol/wmr.toml's defaults at boot (app/control/app_main.c). */",
             "#ifndef WMR_GENERATED_ROBOT_PARAMS_H", "#define WMR_GENERATED_ROBOT_PARAMS_H", "",
             '#include "wmr_params.h"', "", f'#define WMR_ROBOT_NAME "{robot.name}"', "",
             "static inline void wmr_robot_params_defaults(wmr_params_t *params)", "{"]
    for name, value in params.items():
        spec = PARAMS_BY_NAME[name]
        literal = f"{int(round(value))}u" if spec.type != ParamType.F32 else _c_float(value)
        lines.append(f"    params->{name} = {literal};")
    lines += ["}", "", "#endif", ""]
    return "\n".join(lines)


def read_robot_header(path: Path) -> dict[str, float]:
    """The parameter values a robot_params.h sets (the Python twin's compiled-in defaults)."""
    return {m.group(1): float(m.group(2).rstrip("uf")) for m in
            re.finditer(r"params->(\w+) = ([-0-9.e+]+[uf]?);", path.read_text())}
