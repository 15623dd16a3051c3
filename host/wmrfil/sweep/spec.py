"""The sweep spec: a TOML file (docs/sweep.md), read and checked into frozen dataclasses.

Every problem is a SpecError whose one-line message names the file and the key
(`spec.toml: variation.mass: empty range [0.2, 0.2]`); `host-tool sweep` prints it and exits 2.
"""
from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..controllers import CONTROLLER_NAMES, SWEEP_CONTROLLER_NAMES
from ..disturbances import PRESETS
from ..errors import InputError
from ..input_limits import read_text_file
from ..model import PlantKind
from ..robots import load_robot
from ..trajectories import PAPER_PATHS

# robot parameters a variation may act on: PhysicalParams fields, its MotorParams fields (the motor
# constants), the wheel loop's gains, the payload and the eq. 12 alpha directly
PHYSICAL_KEYS = ("mass", "inertia", "com_offset", "wheel_radius", "tire_radius", "track")
MOTOR_KEYS = ("armature_resistance", "torque_constant", "back_emf_constant", "viscous_friction",
              "rotor_gear_inertia")
LOOP_KEYS = ("kff", "kp", "kd")  # the robot file's [wheel_loop] (a factor on 0 stays 0)
VARIATION_KEYS = (*PHYSICAL_KEYS, *MOTOR_KEYS, *LOOP_KEYS, "payload_kg", "alpha")
FIRMWARE_CONTROLLERS = ("proposed", "proposed-paper", "kinematic")  # fil/controller_build.py (the firmware's)
FIRMWARE_TARGETS = ("native", "qemu")


class SpecError(InputError):
    """A sweep spec that cannot be used; the message names the key."""


@dataclass(frozen=True)
class Distribution:
    """One parameter's spread. Relative (factor 1 + draw) for every key but payload_kg (kg, added)."""

    kind: str  # "normal" (draw ~ N(0, sigma), cut at +-3 sigma) or "uniform" (draw ~ U(low, high))
    low: float = 0.0
    high: float = 0.0
    sigma: float = 0.0


@dataclass(frozen=True)
class RandomPaths:
    count: int = 0
    seed: int = 0
    duration: float = 30.0
    speed_fraction: float = 0.5  # peak path speed as a fraction of the robot's u_max (and its turn rate of w_max)


@dataclass(frozen=True)
class FirmwareSubset:
    variations: int = 0  # the first N variations of each condition also run on the emulated robot
    controllers: tuple[str, ...] = FIRMWARE_CONTROLLERS
    target: str = "native"


@dataclass(frozen=True)
class SweepSpec:
    name: str
    robots: tuple[str, ...]  # the nominal robots; each condition runs on each (the `robot` key column)
    variations: int
    seeds: tuple[int, ...]
    plant: PlantKind
    duration: float | None
    batch_size: int
    variation: dict[str, Distribution]
    paths: tuple[str, ...]  # paper path names
    path_files: tuple[str, ...]  # CSV files (absolute)
    random_paths: RandomPaths
    disturbances: tuple[str, ...]
    noise_sigmas: tuple[float, ...]
    controllers: tuple[str, ...]
    proposed: tuple[str, ...]  # the controllers whose win rates against the others are reported
    firmware: FirmwareSubset = field(default_factory=FirmwareSubset)

    @property
    def robot(self) -> str:
        """The first (with one robot: the) nominal robot."""
        return self.robots[0]

    @property
    def baselines(self) -> tuple[str, ...]:
        return tuple(c for c in self.controllers if c not in self.proposed)


_SCHEMA: dict[str, tuple[str, ...]] = {
    "sweep": ("name", "robot", "robots", "variations", "seeds", "plant", "duration", "batch_size"),
    "variation": VARIATION_KEYS,
    "paths": ("names", "files", "random"),
    "disturbances": ("names", "noise_sigma"),
    "controllers": ("names", "proposed"),
    "firmware": ("variations", "controllers", "target"),
}


class _Reader:
    def __init__(self, source: str) -> None:
        self.source = source

    def fail(self, key: str, problem: str) -> SpecError:
        return SpecError(f"{self.source}: {key}: {problem}")

    def known(self, table: dict[str, Any], prefix: str, allowed: tuple[str, ...]) -> None:
        for key in table:
            if key not in allowed:
                raise self.fail(f"{prefix}{key}", f"unknown key (known: {', '.join(allowed)})")

    def number(self, value: Any, key: str, low: float | None = None, integer: bool = False) -> float:
        ok = isinstance(value, int) if integer else isinstance(value, (int, float))
        if isinstance(value, bool) or not ok or not math.isfinite(value):
            raise self.fail(key, f"expected {'an integer' if integer else 'a number'}, got {value!r}")
        if low is not None and value < low:
            raise self.fail(key, f"must be >= {low:g}, got {value!r}")
        return value

    def names(self, value: Any, key: str, known: tuple[str, ...] | None, what: str) -> tuple[str, ...]:
        if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
            raise self.fail(key, f"expected a list of {what} names, got {value!r}")
        if known is not None:
            for v in value:
                if v not in known:
                    raise self.fail(key, f"unknown {what} '{v}' (known: {', '.join(known)})")
        if len(set(value)) != len(value):
            raise self.fail(key, f"a {what} is listed twice")
        return tuple(value)

    def distribution(self, value: Any, key: str) -> Distribution:
        if not isinstance(value, dict) or len(value) != 1:
            raise self.fail(key, "expected one of { normal = SIGMA } or { uniform = [LOW, HIGH] }")
        (kind, arg), = value.items()
        if kind == "normal":
            sigma = self.number(arg, f"{key}.normal")
            if not sigma > 0:
                raise self.fail(f"{key}.normal", f"sigma must be > 0, got {sigma!r}")
            return Distribution("normal", sigma=float(sigma))
        if kind == "uniform":
            if not isinstance(arg, list) or len(arg) != 2:
                raise self.fail(f"{key}.uniform", f"expected [LOW, HIGH], got {arg!r}")
            low, high = (float(self.number(v, f"{key}.uniform")) for v in arg)
            if not low < high:
                raise self.fail(f"{key}.uniform", f"empty range [{low:g}, {high:g}] (LOW must be < HIGH)")
            return Distribution("uniform", low=low, high=high)
        raise self.fail(f"{key}.{kind}", "unknown distribution (known: normal, uniform)")


def parse_spec(text: str, source: str = "spec", base_dir: Path | None = None) -> SweepSpec:
    r = _Reader(source)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SpecError(f"{source}: not valid TOML: {exc}") from None
    r.known(data, "", tuple(_SCHEMA))
    for table in data:
        if not isinstance(data[table], dict):
            raise r.fail(table, "expected a table ([" + table + "])")
        r.known(data[table], f"{table}.", _SCHEMA[table])
    sweep = data.get("sweep", {})
    if "robot" in sweep and "robots" in sweep:
        raise r.fail("sweep.robots", "give robot or robots, not both")
    robots_key = "sweep.robots" if "robots" in sweep else "sweep.robot"
    robots = r.names(sweep["robots"], robots_key, None, "robot") if "robots" in sweep else \
        (sweep.get("robot", "table2"),)
    if not robots:
        raise r.fail(robots_key, "empty list")
    physical_robots = []
    for name in robots:
        try:
            robot_file = load_robot(str(name))
        except InputError as exc:
            raise r.fail(robots_key, str(exc)) from None
        if robot_file.physical is not None:
            physical_robots.append(name)
    robot = robots[0]
    variations = int(r.number(sweep.get("variations", 100), "sweep.variations", 1, integer=True))
    seeds_raw = sweep.get("seeds", [0])
    if not isinstance(seeds_raw, list) or not seeds_raw:
        raise r.fail("sweep.seeds", f"expected a non-empty list of integers, got {seeds_raw!r}")
    seeds = tuple(int(r.number(s, "sweep.seeds", 0, integer=True)) for s in seeds_raw)
    if len(set(seeds)) != len(seeds):
        raise r.fail("sweep.seeds", "a seed is listed twice")
    try:
        plant = PlantKind(sweep.get("plant", "dynamic"))
    except ValueError:
        raise r.fail("sweep.plant", f"unknown plant {sweep.get('plant')!r} (known: kinematic, dynamic)") from None
    duration = sweep.get("duration")
    if duration is not None:
        duration = float(r.number(duration, "sweep.duration", 0.1))
    batch_size = int(r.number(sweep.get("batch_size", 200), "sweep.batch_size", 1, integer=True))

    variation = {k: r.distribution(v, f"variation.{k}") for k, v in sorted(data.get("variation", {}).items())}
    if robot != "table2" and len(robots) == 1 or len(robots) > 1 and not physical_robots:
        physical = [k for k in variation if k in (*PHYSICAL_KEYS, *MOTOR_KEYS, "payload_kg")]
        if physical:
            raise r.fail(f"variation.{physical[0]}", f"robot '{robot}' has only identified alpha values: vary "
                                                     f"'alpha' (or use robot 'table2')")

    paths = data.get("paths", {"names": list(PAPER_PATHS)})
    names = r.names(paths.get("names", []), "paths.names", PAPER_PATHS, "path")
    files_raw = paths.get("files", [])
    if not isinstance(files_raw, list) or not all(isinstance(f, str) for f in files_raw):
        raise r.fail("paths.files", f"expected a list of CSV file names, got {files_raw!r}")
    files = []
    for f in files_raw:
        p = Path(f) if Path(f).is_absolute() or base_dir is None else base_dir / f
        if not p.is_file():
            raise r.fail("paths.files", f"no such file: {f}")
        files.append(str(p.resolve()))
    rnd = paths.get("random", {})
    if not isinstance(rnd, dict):
        raise r.fail("paths.random", "expected a table { count = N, seed = S, duration = T }")
    r.known(rnd, "paths.random.", ("count", "seed", "duration", "speed_fraction"))
    random_paths = RandomPaths(int(r.number(rnd.get("count", 0), "paths.random.count", 0, integer=True)),
                               int(r.number(rnd.get("seed", 0), "paths.random.seed", 0, integer=True)),
                               float(r.number(rnd.get("duration", 30.0), "paths.random.duration", 1.0)),
                               float(r.number(rnd.get("speed_fraction", 0.5), "paths.random.speed_fraction", 0.01)))
    if random_paths.speed_fraction > 1:
        raise r.fail("paths.random.speed_fraction", f"must be <= 1, got {random_paths.speed_fraction:g}")
    if not names and not files and not random_paths.count:
        raise r.fail("paths", "no path: give names, files or random.count")

    dist = data.get("disturbances", {})
    disturbances = r.names(dist.get("names", ["none"]), "disturbances.names", None, "disturbance")
    for d in disturbances:
        for part in d.split("+"):
            if part not in PRESETS:
                raise r.fail("disturbances.names", f"unknown disturbance '{part}' (known: {', '.join(PRESETS)}; "
                                                   f"join with '+')")
    if not disturbances:
        raise r.fail("disturbances.names", "empty list")
    noise_raw = dist.get("noise_sigma", [0.0])
    if not isinstance(noise_raw, list) or not noise_raw:
        raise r.fail("disturbances.noise_sigma", f"expected a non-empty list of numbers, got {noise_raw!r}")
    noise = tuple(float(r.number(s, "disturbances.noise_sigma", 0.0)) for s in noise_raw)

    ctrl = data.get("controllers", {})
    controllers = r.names(ctrl.get("names", list(CONTROLLER_NAMES)), "controllers.names", SWEEP_CONTROLLER_NAMES,
                          "controller")
    if not controllers:
        raise r.fail("controllers.names", "empty list")
    proposed_raw = ctrl.get("proposed", "proposed")
    proposed = (proposed_raw,) if isinstance(proposed_raw, str) else \
        r.names(proposed_raw, "controllers.proposed", None, "controller")
    for name in proposed:
        if name not in controllers:
            raise r.fail("controllers.proposed", f"'{name}' is not among controllers.names")
    if not proposed or len(proposed) == len(controllers) > 1:
        raise r.fail("controllers.proposed", "name one controller or more, and leave at least one baseline")

    fw = data.get("firmware", {})
    fw_controllers = r.names(fw.get("controllers", [c for c in FIRMWARE_CONTROLLERS if c in controllers]),
                             "firmware.controllers", FIRMWARE_CONTROLLERS, "firmware controller")
    target = fw.get("target", "native")
    if target not in FIRMWARE_TARGETS:
        raise r.fail("firmware.target", f"unknown target '{target}' (known: {', '.join(FIRMWARE_TARGETS)})")
    fw_variations = int(r.number(fw.get("variations", 0), "firmware.variations", 0, integer=True))
    if fw_variations > variations:
        raise r.fail("firmware.variations", f"{fw_variations} is more than sweep.variations ({variations})")
    if fw_variations and robots != ("table2",):
        raise r.fail("firmware.variations", "the emulated robot is the physical table-2 robot: use robot 'table2'")

    return SweepSpec(name=str(sweep.get("name", Path(source).stem)), robots=robots, variations=variations,
                     seeds=seeds, plant=plant, duration=duration, batch_size=batch_size, variation=variation,
                     paths=names, path_files=tuple(files), random_paths=random_paths, disturbances=disturbances,
                     noise_sigmas=noise, controllers=controllers, proposed=proposed,
                     firmware=FirmwareSubset(fw_variations, fw_controllers, target))


def load_spec(path: str | Path) -> SweepSpec:
    path, text = read_text_file(path, "sweep spec", SpecError)
    return parse_spec(text, str(path), path.parent)
