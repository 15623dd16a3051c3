"""A spec expanded into runs and batches.

A run is one (engine, robot, seed, path, disturbance, noise level, controller, variation); its key is those
values, which is how the results file names it. Runs of one condition (everything but the
variation) with the same controller share the path and the controller's nominal model, so they go to
the batched kernel together: a batch is a fixed slice of variations [start, stop), the same slices
on every run of the sweep, so a resumed sweep recomputes exactly the batches it had not finished.
Firmware runs (engine "firmware") are one emulated robot each.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Iterator

from ..trajectories import Trajectory, trajectory_by_name
from .random_path import RandomPath
from .spec import SweepSpec

KEY_FIELDS = ("engine", "robot", "seed", "path", "disturbance", "noise_sigma", "controller", "variation")
SIM, FIRMWARE = "sim", "firmware"


@dataclass(frozen=True)
class Batch:
    engine: str
    robot: str  # the nominal robot (one of the spec's robots)
    seed: int
    path: str  # a paper path name, a CSV file's path, or random-SEED-INDEX
    disturbance: str
    noise_sigma: float
    controller: str
    start: int  # variations [start, stop)
    stop: int

    def keys(self) -> list[tuple[object, ...]]:
        return [run_key(self.engine, self.robot, self.seed, path_label(self.path), self.disturbance, self.noise_sigma,
                        self.controller, v) for v in range(self.start, self.stop)]

    @property
    def size(self) -> int:
        return self.stop - self.start


def run_key(engine: str, robot: str, seed: int, path: str, disturbance: str, noise_sigma: float, controller: str,
            variation: int) -> tuple[object, ...]:
    """The key as the results file stores it (every field as text), so keys read back compare equal."""
    return (engine, robot, str(seed), path, disturbance, repr(float(noise_sigma)), controller, str(variation))


def path_label(path: str) -> str:
    """How a path is named in results: CSV files by file name (the spec lists them with their folder)."""
    return Path(path).name if path.lower().endswith(".csv") else path


def path_names(spec: SweepSpec) -> list[str]:
    rnd = spec.random_paths
    return [*spec.paths, *spec.path_files, *(f"random-{rnd.seed}-{i}" for i in range(rnd.count))]


def make_path(spec: SweepSpec, name: str, robot: str | None = None) -> Trajectory:
    """A path of the spec; a random one is scaled to the limits of `robot` (default the spec's first)."""
    if name.startswith("random-"):
        _, seed, index = name.split("-")
        from ..model import robot_by_name
        rnd = spec.random_paths
        return RandomPath(int(seed), int(index), rnd.duration, rnd.speed_fraction,
                          limits=robot_by_name(robot or spec.robot).limits)
    return trajectory_by_name(name)


def batches(spec: SweepSpec) -> Iterator[Batch]:
    """Every batch of the sweep, simulator batches first, in a fixed order."""
    for robot in spec.robots:
        for seed in spec.seeds:
            for path in path_names(spec):
                for dist in spec.disturbances:
                    for sigma in spec.noise_sigmas:
                        for ctrl in spec.controllers:
                            for start in range(0, spec.variations, spec.batch_size):
                                yield Batch(SIM, robot, seed, path, dist, sigma, ctrl, start,
                                            min(start + spec.batch_size, spec.variations))
    fw = spec.firmware
    for robot in spec.robots:
        for seed in spec.seeds:
            for path in path_names(spec):
                for dist in spec.disturbances:
                    for ctrl in fw.controllers:
                        for v in range(fw.variations):
                            yield Batch(FIRMWARE, robot, seed, path, dist, 0.0, ctrl, v, v + 1)
