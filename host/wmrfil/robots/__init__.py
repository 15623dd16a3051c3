"""Robot files: one TOML description of a robot, and the one loader every command uses.

A built-in robot is a file in this package (`table2.toml`, ...); `--robot NAME|FILE` takes either.
The schema (every key, its unit and its accepted range) is `SCHEMA` below and docs/model.md;
errors name the file and the key: unknown key, missing value, wrong type, unit out of range.
"""
from __future__ import annotations

import hashlib
import math
import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from ..errors import InputError
from ..model import Limits, MotorParams, PhysicalParams, RobotParams, WheelLoopGains, alpha_from_physical

DEFAULT_ROBOT = "table2"


class RobotFileError(InputError):
    """A robot file is missing, malformed or out of range; the message names the file and the key."""


@dataclass(frozen=True)
class Key:
    unit: str
    low: float
    high: float
    required: bool = True
    integer: bool = False
    low_open: bool = False  # low itself is not accepted


# section -> key -> (unit, range). A section marked optional may be absent as a whole.
SCHEMA: dict[str, dict[str, Key]] = {
    "geometry": {
        "wheel_radius": Key("m", 0.005, 0.5),
        "track": Key("m", 0.05, 2.0),
        "a": Key("m", 0.01, 2.0),
        "tire_radius": Key("m", 0.005, 0.5, required=False),
        "com_offset": Key("m", -1.0, 1.0, required=False),
    },
    "body": {
        "mass": Key("kg", 0.0, 1000.0, low_open=True),
        "inertia": Key("kg m^2", 0.0, 1000.0, low_open=True),
    },
    "motor": {
        "armature_resistance": Key("ohm", 0.0, 1000.0, low_open=True),
        "torque_constant": Key("N m/A", 0.0, 100.0, low_open=True),
        "back_emf_constant": Key("V s/rad", 0.0, 100.0, low_open=True),
        "viscous_friction": Key("N m s/rad", 0.0, 10.0),
        "rotor_gear_inertia": Key("kg m^2", 0.0, 10.0),
        "supply_voltage": Key("V", 0.0, 100.0, low_open=True),
    },
    "encoder": {
        "counts_per_rev": Key("counts", 1, 1_000_000, integer=True),
    },
    "wheel_loop": {
        "kff": Key("s/rad", 0.0, 10.0),
        "kp": Key("s/rad", 0.0, 10.0),
        "kd": Key("s^2/rad", 0.0, 10.0),
        "rate_hz": Key("Hz", 10, 1000, integer=True),
    },
    "limits": {
        "u_max": Key("m/s", 0.01, 10.0),
        "w_max": Key("rad/s", 0.01, 20.0),
        "du_max": Key("m/s^2", 0.0, 100.0, required=False),
        "dw_max": Key("rad/s^2", 0.0, 100.0, required=False),
    },
    "dynamics": {
        "alpha": Key("1", -100.0, 100.0),  # six values, eq. 12; alpha1, alpha2 > 0
    },
}
# sections a file may leave out: an identified set has alpha but no motor; a physical robot
# has motor + body + wheel loop and gets alpha from them (it may also carry an identified alpha);
# an identified set with a [wheel_loop] (and no body or motor) is emulated at eq.-12 level
# (fil/eq12_plant.py: the duty is the setpoint of the robot's own speed loop, docs/emulator.md)
OPTIONAL_SECTIONS = {"body", "motor", "wheel_loop", "dynamics", "encoder"}
TOP_LEVEL = {"name": str, "description": str, "based_on": str}
PHYSICAL = ("body", "motor", "wheel_loop")


@dataclass(frozen=True)
class Robot:
    """One robot file, checked. `params()` is the simulator's view, `motor_robot()` the emulator's."""

    name: str
    source: str
    description: str
    a: float
    limits: Limits
    wheel_radius: float
    track: float
    counts_per_rev: int
    physical: PhysicalParams | None
    wheel_loop: WheelLoopGains | None
    identified_alpha: tuple[float, ...] | None
    text_hash: int = 0  # first 4 bytes (LE) of the SHA-256 of the file's text: BUILD_INFO.robot_hash

    @property
    def emulatable(self) -> bool:
        return self.wheel_loop is not None and (self.physical is not None or self.identified_alpha is not None)

    @property
    def eq12_level(self) -> bool:
        """Emulated at eq.-12 level: an identified alpha and a firmware wheel loop, no motor
        (fil/eq12_plant.py, docs/emulator.md)."""
        return self.physical is None and self.wheel_loop is not None and self.identified_alpha is not None

    def alpha(self, payload_kg: float = 0.0) -> tuple[float, ...]:
        """Eq. 12's alpha: the identified set when the file has one, else eq. 13 (generalised) from
        the body, the motors and the wheel loop."""
        if payload_kg and self.physical is None:
            raise RobotFileError(f"robot '{self.name}' has no [body]/[motor]: a payload cannot be added to it")
        if self.identified_alpha is not None and not payload_kg:
            return self.identified_alpha
        if self.physical is None or self.wheel_loop is None:
            raise RuntimeError("invariant broken: self.physical or self.wheel_loop is None")
        return tuple(float(v) for v in alpha_from_physical(self.physical.with_payload(payload_kg), self.wheel_loop))

    def derived_alpha(self) -> tuple[float, ...] | None:
        if self.physical is None or self.wheel_loop is None:
            return None
        return tuple(float(v) for v in alpha_from_physical(self.physical, self.wheel_loop))

    def params(self, payload_kg: float = 0.0) -> RobotParams:
        name = self.name if not payload_kg else f"{self.name}+{payload_kg:g}kg"
        return RobotParams(alpha=self.alpha(payload_kg), a=self.a, wheel_radius=self.wheel_radius,  # type: ignore[arg-type]
                           track=self.track, limits=self.limits, name=name)

    def motor_robot(self):  # type: ignore[no-untyped-def]
        """The emulator's plant parameters: fil/motor_plant.py MotorRobotParams for a robot with a
        body and motors, fil/eq12_plant.py Eq12RobotParams for an identified eq.-12 set with a
        [wheel_loop] (fil/eq12_plant.make_plant builds either)."""
        from ..fil.motor_plant import EncoderParams, MotorRobotParams
        if not self.emulatable:
            raise RobotFileError(f"robot '{self.name}' ({self.source}) has no [wheel_loop] (and no [body], [motor]): "
                                 "it can be simulated (eq. 12) but not emulated")
        self.check_firmware_safe()
        if self.eq12_level:
            from ..fil.eq12_plant import Eq12RobotParams
            if self.wheel_loop is None:
                raise RuntimeError("invariant broken: an eq.-12-level robot without a wheel loop")
            return Eq12RobotParams(robot=self.params(), kff=self.wheel_loop.kff,
                                   encoder=EncoderParams(self.counts_per_rev))
        if self.physical is None:
            raise RuntimeError("invariant broken: self.physical is None")
        return MotorRobotParams(physical=self.physical, encoder=EncoderParams(self.counts_per_rev), a=self.a)

    def firmware_problems(self) -> list[str]:
        """Why the firmware must not run this robot: parameters outside protocol/wmr.toml's ranges,
        a wheel loop unstable when sampled at its rate on this robot's motors (robots/wheel_loop.py)."""
        from .wheel_loop import eq12_wheel_loop_problems, firmware_envelope_problems, wheel_loop_problems
        problems = firmware_envelope_problems(self.firmware_params())
        if self.physical is not None and self.wheel_loop is not None:
            problems += wheel_loop_problems(self.physical, self.wheel_loop)
        elif self.eq12_level:
            if self.wheel_loop is None or self.identified_alpha is None:
                raise RuntimeError("invariant broken: an eq.-12-level robot without a wheel loop or alpha")
            problems += eq12_wheel_loop_problems(self.identified_alpha, self.wheel_loop)
        return problems

    def check_firmware_safe(self) -> None:
        """RobotFileError naming every problem when the firmware must not run this robot."""
        problems = self.firmware_problems()
        if problems:
            raise RobotFileError(f"robot '{self.name}' ({self.source}) cannot run on the firmware (emulated or "
                                 f"flashed): {'; '.join(problems)} (docs/emulator.md); it can be simulated "
                                 "(--plant dynamic)")

    def firmware_params(self) -> dict[str, float]:
        """The firmware parameters (protocol/wmr.toml names) this robot fixes."""
        lim = self.limits
        out = {"a": self.a, "wheel_radius": self.wheel_radius, "track": self.track,
               "counts_per_rev": float(self.counts_per_rev), "u_max": lim.u_max, "w_max": lim.w_max,
               "du_max": 0.0 if math.isinf(lim.du_max) else lim.du_max,
               "dw_max": 0.0 if math.isinf(lim.dw_max) else lim.dw_max}
        if self.wheel_loop is not None:
            out.update(pd_kp=self.wheel_loop.kp, pd_kd=self.wheel_loop.kd, pd_kff=self.wheel_loop.kff)
        return out


def robot_text_hash(text: str) -> int:
    """What BUILD_INFO.robot_hash reports for a robot file of this text."""
    return int.from_bytes(hashlib.sha256(text.encode()).digest()[:4], "little")


def builtin_names() -> list[str]:
    return sorted(p.name[:-5] for p in resources.files(__package__).iterdir() if p.name.endswith(".toml"))


def _resolve(spec: str) -> tuple[str, str]:
    """(text, source) of a built-in name or a file path."""
    if spec.endswith(".toml") or "/" in spec or Path(spec).is_file():
        path = Path(spec)
        try:
            return path.read_text(), str(path)
        except FileNotFoundError:
            raise RobotFileError(f"robot file {path}: no such file") from None
        except (OSError, UnicodeDecodeError) as exc:
            raise RobotFileError(f"robot file {path}: cannot read: {exc}") from None
    names = builtin_names()
    if spec not in names:
        raise RobotFileError(f"unknown robot '{spec}' (built-in: {', '.join(names)}; or a robot file FILE.toml)")
    res = resources.files(__package__) / f"{spec}.toml"
    return res.read_text(), f"built-in {spec}.toml"


def _number(source: str, where: str, value: object, key: Key) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise RobotFileError(f"{source}: {where} must be a number [{key.unit}], got {value!r}")
    v = float(value)
    if key.integer and v != int(v):
        raise RobotFileError(f"{source}: {where} must be a whole number [{key.unit}], got {value!r}")
    low_ok = v > key.low if key.low_open else v >= key.low
    if not (math.isfinite(v) and low_ok and v <= key.high):
        bracket = "(" if key.low_open else "["
        raise RobotFileError(f"{source}: {where} = {value!r} {key.unit} is out of range "
                             f"{bracket}{key.low:g}, {key.high:g}]")
    return v


def parse_robot(text: str, source: str, fallback_name: str = "custom") -> Robot:
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise RobotFileError(f"{source}: not valid TOML: {exc}") from None
    for key, value in doc.items():
        if key in TOP_LEVEL:
            if not isinstance(value, TOP_LEVEL[key]):
                raise RobotFileError(f"{source}: {key} must be a string, got {value!r}")
        elif key not in SCHEMA:
            raise RobotFileError(f"{source}: unknown key '{key}' (sections: {', '.join(SCHEMA)})")
        elif not isinstance(value, dict):
            raise RobotFileError(f"{source}: '{key}' must be a [section]")
    values: dict[str, dict[str, object]] = {}
    for section, keys in SCHEMA.items():
        table = doc.get(section)
        if table is None:
            if section not in OPTIONAL_SECTIONS:
                raise RobotFileError(f"{source}: missing section [{section}]")
            continue
        for key in table:
            if key not in keys:
                raise RobotFileError(f"{source}: unknown key '{section}.{key}' (known: {', '.join(keys)})")
        out: dict[str, object] = {}
        for key, spec in keys.items():
            where = f"{section}.{key}"
            if key not in table:
                if spec.required:
                    raise RobotFileError(f"{source}: missing value {where} [{spec.unit}]")
                continue
            if section == "dynamics":
                alpha = table[key]
                if not isinstance(alpha, list) or len(alpha) != 6:
                    raise RobotFileError(f"{source}: {where} must be a list of 6 numbers (eq. 12), got {alpha!r}")
                out[key] = tuple(_number(source, f"{where}[{i + 1}]", v, spec) for i, v in enumerate(alpha))
                if not (out[key][0] > 0 and out[key][1] > 0):  # type: ignore[index]
                    raise RobotFileError(f"{source}: {where}: alpha1 and alpha2 (inertia terms) must be > 0")
            else:
                out[key] = _number(source, where, table[key], spec)
        values[section] = out
    present = [s for s in PHYSICAL if s in values]
    eq12_level = present == ["wheel_loop"] and "dynamics" in values  # an identified set the firmware drives
    if eq12_level:
        present = []
    if present and len(present) != len(PHYSICAL):
        missing = [s for s in PHYSICAL if s not in values]
        raise RobotFileError(f"{source}: missing section [{missing[0]}] (a physical robot needs "
                             f"{', '.join(f'[{s}]' for s in PHYSICAL)})")
    if not present and "dynamics" not in values:
        raise RobotFileError(f"{source}: missing section [dynamics] (or [body], [motor] and [wheel_loop] to derive it)")
    geo, lim = values["geometry"], values["limits"]
    wheel_radius, track = float(geo["wheel_radius"]), float(geo["track"])  # type: ignore[arg-type]
    physical = wheel_loop = None
    if present:
        body, motor, loop = values["body"], values["motor"], values["wheel_loop"]
        physical = PhysicalParams(mass=body["mass"], inertia=body["inertia"], wheel_radius=wheel_radius,  # type: ignore[arg-type]
                                  tire_radius=geo.get("tire_radius", wheel_radius), track=track,  # type: ignore[arg-type]
                                  com_offset=geo.get("com_offset", 0.0), motor=MotorParams(**motor))  # type: ignore[arg-type]
        wheel_loop = WheelLoopGains(**loop)  # type: ignore[arg-type]
    elif eq12_level:
        wheel_loop = WheelLoopGains(**values["wheel_loop"])  # type: ignore[arg-type]
        if not wheel_loop.kff > 0:
            raise RobotFileError(f"{source}: wheel_loop.kff must be > 0 on an identified (eq.-12-level) robot: "
                                 "the duty is the speed setpoint d / kff of the robot's own loop")
    limits = Limits(float(lim["u_max"]), float(lim["w_max"]),  # type: ignore[arg-type]
                    float(lim.get("du_max", 0.0)) or math.inf, float(lim.get("dw_max", 0.0)) or math.inf)  # type: ignore[arg-type]
    encoder = values.get("encoder", {})
    return Robot(name=str(doc.get("name", fallback_name)), source=source, description=str(doc.get("description", "")),
                 a=float(geo["a"]), limits=limits, wheel_radius=wheel_radius, track=track,  # type: ignore[arg-type]
                 counts_per_rev=int(encoder.get("counts_per_rev", 1320)),  # type: ignore[call-overload]
                 physical=physical, wheel_loop=wheel_loop,
                 identified_alpha=values.get("dynamics", {}).get("alpha"),  # type: ignore[arg-type]
                 text_hash=robot_text_hash(text))


def load_robot(spec: str | None = None) -> Robot:
    """A built-in robot by name, or a robot file by path (default: the table-2 robot)."""
    spec = spec or DEFAULT_ROBOT
    text, source = _resolve(spec)
    return parse_robot(text, source, Path(spec).stem)
