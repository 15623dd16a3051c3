"""firmware/generated/robot_params.h: the firmware's compiled-in robot parameters, from a robot file.

`host-tool export --robot NAME|FILE` writes it beside gain_mlp.h; the committed one is the default
robot's (tests/robot/test_robot_files.py checks it is current). It sets every parameter protocol/wmr.toml
leaves to the robot file (default = "robot file"), the firmware applies it at boot (app/control/app_main.c), the Python twin reads the same header
(fil/reference_firmware.py), and `track`/`teleop` still compare the firmware's values with the
robot file at connect.
"""
from __future__ import annotations

import re
import struct
from dataclasses import dataclass
from pathlib import Path

from ..protocol import PARAMS, PARAMS_BY_NAME, ParamType
from . import Robot, RobotFileError

HEADER_NAME = "robot_params.h"


def _c_float(value: float) -> str:
    f32 = struct.unpack("<f", struct.pack("<f", value))[0]
    return f"{f32!r}f" if "e" in repr(f32) or "." in repr(f32) else f"{f32!r}.0f"


def robot_owned_params() -> list[str]:
    """The parameters whose default is the robot file's (default = "robot file" in protocol/wmr.toml)."""
    return [p.name for p in PARAMS if p.default is None]


def render_robot_header(robot: Robot) -> str:
    robot.check_firmware_safe()
    if robot.wheel_loop is None:
        raise RobotFileError(f"robot '{robot.name}' ({robot.source}) has no [wheel_loop]: the firmware boots with the "
                             "robot file's wheel-loop gains (pd_kp, pd_kd, pd_kff), so it can be simulated (eq. 12) "
                             "but not emulated or exported")
    params = robot.firmware_params()
    missing = [name for name in robot_owned_params() if name not in params]
    if missing:
        raise RobotFileError(f"robot '{robot.name}' ({robot.source}) gives no {', '.join(missing)}: the firmware boots "
                             "with the robot file's values of these (a robot file for the firmware needs [wheel_loop])")
    lines = [f"/* Generated from robot file {robot.name} ({robot.source}) by host-tool export --robot;",
             " * do not edit, regenerate. The firmware's compiled-in robot parameters (protocol names),",
             " * the defaults protocol/wmr.toml leaves to the robot file (app/control/app_main.c applies",
             " * them at boot; BUILD_INFO reports the name and hash). */",
             "#ifndef WMR_GENERATED_ROBOT_PARAMS_H", "#define WMR_GENERATED_ROBOT_PARAMS_H", "",
             '#include "wmr_params.h"', "", f'#define WMR_ROBOT_NAME "{robot.name}"',
             f"#define WMR_ROBOT_FILE_HASH 0x{robot.text_hash:08X}u /* SHA-256 of the file's text, first 4 bytes LE */",
             "", "static inline void wmr_robot_params_defaults(wmr_params_t *params)", "{"]
    for name, value in params.items():
        spec = PARAMS_BY_NAME[name]
        if spec.default is not None:
            raise RobotFileError(f"robot '{robot.name}': {name} has a protocol default, not a robot one "
                                 "(protocol/wmr.toml)")
        literal = f"{int(round(value))}u" if spec.type != ParamType.F32 else _c_float(value)
        lines.append(f"    params->{name} = {literal};")
    lines += ["}", "", "#endif", ""]
    return "\n".join(lines)


@dataclass(frozen=True)
class RobotHeader:
    """What a robot_params.h says: the robot file's name and hash, and the values it sets."""
    name: str
    text_hash: int
    params: dict[str, float]


def read_robot_header_info(path: Path) -> RobotHeader:
    text = path.read_text()
    name = re.search(r'#define WMR_ROBOT_NAME "([^"]*)"', text)
    text_hash = re.search(r"#define WMR_ROBOT_FILE_HASH 0x([0-9A-Fa-f]{8})u", text)
    return RobotHeader(name.group(1) if name else "", int(text_hash.group(1), 16) if text_hash else 0,
                       read_robot_header(path))


def read_robot_header(path: Path) -> dict[str, float]:
    """The parameter values a robot_params.h sets (the Python twin's compiled-in defaults)."""
    return {m.group(1): float(m.group(2).rstrip("uf")) for m in
            re.finditer(r"params->(\w+) = ([-0-9.e+]+[uf]?);", path.read_text())}
