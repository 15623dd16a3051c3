#!/usr/bin/env python3
"""Issue 18's measurement: every controller on >= 1,000 runs over the shipped robots' variations.

    .venv/bin/python tools/controller_sweep.py [--variations 8] [--random 40] [--out sweep.json]
    .venv/bin/python tools/controller_sweep.py --table sweep.json...   (the README tables again)

Conditions: each shipped robot x {none, the paper's disturbance, slip (+ a payload on table2)}.
Runs per condition: the paper's four paths x `variations` robot variations (every alpha times
U(0.9, 1.1), as the training's spread; table2 with a U(0, 0.6) kg payload too), plus `random`
runs on randomly generated paths, each its own path and variation: half drawn from the training's
family (circles, lemniscates, lines of random size), half sums of random sinusoids, a family the
network never saw; the robot starts at rest 0-0.5 m from the path's start, at a random angle to it.
All controllers see the nominal robot and run on the same runs (same true robot, path, start).

Runs on wmrfil.batch_sim (the compiled batched plant, equal to wmrfil.sim within 1e-9), one batch
per (condition, path family); `host-tool sweep` (issue 16) was not on main when this was written.

Statistics per condition: the median IAE of each controller; a controller "wins" the condition
when its median IAE is at most every baseline's; the share of conditions won, with a 95 %
bootstrap interval (runs resampled within each condition, 2000 resamples); and the per-run win
rate against each baseline (share of runs with IAE <= the baseline's), with its bootstrap interval.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "host"))
from wmrfil.batch_sim import BatchPlant, run_batch  # noqa: E402
from wmrfil.controllers import BASELINES, make_controller  # noqa: E402
from wmrfil.disturbances import Disturbance, parse_disturbance  # noqa: E402
from wmrfil.model import ROBOT_NAMES, PlantKind, RobotParams, robot_by_name  # noqa: E402
from wmrfil.trajectories import PAPER_PATHS, Circle, Lemniscate, Line, Reference, trajectory_by_name  # noqa: E402

PROPOSED = ("proposed", "proposed-paper")
CONTROLLERS = (*BASELINES, *PROPOSED)
TS, PLANT_STEP, RANDOM_DURATION = 0.1, 0.02, 30.0


def condition_disturbance(robot: str, name: str) -> Disturbance:
    if name == "slip":  # the payload only where eq. 13 can carry one (the physical table2 robot)
        return parse_disturbance("slip+payload" if robot == "table2" else "slip")
    return parse_disturbance(name)


@dataclass(frozen=True)
class SinePath:
    """x, y each a sum of three sinusoids plus a drift: a smooth random path (not a training family)."""

    amp: np.ndarray  # (2, 3)
    freq: np.ndarray  # (2, 3) rad/s
    phase: np.ndarray  # (2, 3)
    drift: np.ndarray  # (2,) m/s
    name: str = "sines"
    default_duration: float = RANDOM_DURATION

    @staticmethod
    def draw(rng: np.random.Generator) -> "SinePath":
        freq = rng.uniform(0.15, 0.8, (2, 3))
        amp = rng.uniform(0.1, 1.0, (2, 3)) / freq * 0.25  # each term's speed amp * freq in 0.025-0.25 m/s
        drift = rng.uniform(-0.4, 0.4, 2)
        return SinePath(amp, freq, rng.uniform(0, 2 * np.pi, (2, 3)), drift)

    def sample(self, t: np.ndarray | float) -> Reference:
        t = np.asarray(t, dtype=float)[..., None]
        arg = self.freq[:, None, :] * t + self.phase[:, None, :]  # (2, T, 3)
        pos = (self.amp[:, None, :] * (np.sin(arg) - np.sin(self.phase[:, None, :]))).sum(-1) + self.drift[:, None] * t[..., 0]
        vel = (self.amp[:, None, :] * self.freq[:, None, :] * np.cos(arg)).sum(-1) + self.drift[:, None]
        acc = -(self.amp[:, None, :] * self.freq[:, None, :] ** 2 * np.sin(arg)).sum(-1)
        return Reference(t[..., 0], pos[0], pos[1], vel[0], vel[1], acc[0], acc[1])


def random_path(rng: np.random.Generator, i: int):  # type: ignore[no-untyped-def]
    if i % 2:
        return SinePath.draw(rng)
    kind = rng.integers(0, 3)
    if kind == 0:
        return Circle(radius=float(rng.uniform(0.5, 2.0)), rate=float(rng.choice([-1, 1]) * rng.uniform(0.3, 1.0)))
    if kind == 1:
        return Lemniscate(scale=float(rng.uniform(0.5, 1.5)))
    return Line(slope=float(np.tan(rng.uniform(-1.3, 1.3))))


@dataclass
class Batch:
    """Runs that share a nominal robot, a disturbance and a duration; each row its own true alpha
    and path. Every run starts at rest at the origin heading along x (batch_sim's one initial
    state); a random path is moved so that its start lies 0-0.5 m from the origin."""

    nominal: RobotParams
    disturbance: Disturbance
    alpha: np.ndarray  # (n, 6)
    refs: list[Reference]  # one per row, sampled at k Ts
    labels: list[str]


def run(batch: Batch, controller_name: str) -> np.ndarray:
    """IAE per row (as metrics.integral_errors: samples k = 0..K-1) of one controller."""
    n, steps = len(batch.refs), len(batch.refs[0].t) - 1
    stack = lambda f: np.stack([getattr(r, f) for r in batch.refs], axis=-1)  # noqa: E731  (K+1, n)
    reference = Reference(batch.refs[0].t, *(stack(f) for f in ("x", "y", "x_dot", "y_dot", "x_ddot", "y_ddot")))
    robots = [replace(batch.nominal, alpha=tuple(float(v) for v in row)) for row in batch.alpha]
    plant = BatchPlant.of(PlantKind.DYNAMIC, robots, [batch.disturbance] * n)
    result = run_batch(make_controller(controller_name, batch.nominal), reference, plant, batch.nominal.limits,
                       steps, TS, PLANT_STEP)
    iae = result.iae()
    return np.where(np.isfinite(iae), iae, 1e6)


def variation(robot: str, disturbance: Disturbance, rng: np.random.Generator) -> np.ndarray:
    payload = disturbance.payload_kg + (float(rng.uniform(0.0, 0.6)) if robot == "table2" else 0.0)
    true = robot_by_name(robot, payload)
    return np.asarray(true.alpha) * rng.uniform(0.9, 1.1, 6)


def condition_batches(robot: str, dist_name: str, variations: int, n_random: int, seed: int) -> list[Batch]:
    rng = np.random.default_rng(seed)
    nominal, dist = robot_by_name(robot), condition_disturbance(robot, dist_name)
    plant_dist = Disturbance(**{**dist.__dict__, "payload_kg": 0.0})  # the payload is in the true alpha
    batches = []
    for p in PAPER_PATHS:
        path = trajectory_by_name(p)
        t = np.arange(int(round(path.default_duration / TS)) + 1) * TS
        ref = path.sample(t)
        alpha = np.stack([variation(robot, dist, rng) for _ in range(variations)])
        batches.append(Batch(nominal, plant_dist, alpha, [ref] * variations, [p] * variations))
    t = np.arange(int(round(RANDOM_DURATION / TS)) + 1) * TS
    refs, labels = [], []
    for i in range(n_random):
        path = random_path(rng, i)
        ref = path.sample(t)
        offset, angle = rng.uniform(0.0, 0.5), rng.uniform(-np.pi, np.pi)
        dx, dy = offset * np.cos(angle) - ref.x[0], offset * np.sin(angle) - ref.y[0]
        refs.append(Reference(ref.t, ref.x + dx, ref.y + dy, ref.x_dot, ref.y_dot, ref.x_ddot, ref.y_ddot))
        labels.append("random-" + path.name)
    alpha = np.stack([variation(robot, dist, rng) for _ in range(n_random)])
    batches.append(Batch(nominal, plant_dist, alpha, refs, labels))
    return batches


def sweep(robots: list[str], disturbances: list[str], variations: int, n_random: int) -> list[dict[str, object]]:
    runs: list[dict[str, object]] = []
    t0 = time.monotonic()
    for robot in robots:
        for di, dist_name in enumerate(disturbances):
            seed = 1000 * ROBOT_NAMES.index(robot) + di  # a condition's runs do not depend on what else runs
            batches = condition_batches(robot, dist_name, variations, n_random, seed)
            iae = {c: np.concatenate([run(b, c) for b in batches]) for c in CONTROLLERS}
            labels = [lab for b in batches for lab in b.labels]
            for j, lab in enumerate(labels):
                runs.append({"robot": robot, "disturbance": dist_name, "path": lab,
                             **{c: float(iae[c][j]) for c in CONTROLLERS}})
            print(f"{robot:20s} {dist_name:6s} {len(labels)} runs  " + "  ".join(
                f"{c} {np.median(iae[c]):.2f}" for c in CONTROLLERS) + f"   ({time.monotonic() - t0:.0f} s)",
                file=sys.stderr, flush=True)
    return runs


def _bootstrap(stat, groups: list[np.ndarray], rng: np.random.Generator, n: int = 2000) -> tuple[float, float]:  # type: ignore[no-untyped-def]
    values = [stat([g[rng.integers(0, len(g), len(g))] for g in groups]) for _ in range(n)]
    return float(np.percentile(values, 2.5)), float(np.percentile(values, 97.5))


def tables(runs: list[dict[str, object]]) -> str:
    rng = np.random.default_rng(0)
    conds = sorted({(str(r["robot"]), str(r["disturbance"])) for r in runs}, key=lambda c: (c[0], c[1]))
    group = {c: np.array([[float(r[k]) for k in CONTROLLERS] for r in runs  # type: ignore[arg-type]
                          if (r["robot"], r["disturbance"]) == c]) for c in conds}
    col = {c: i for i, c in enumerate(CONTROLLERS)}
    base = [col[b] for b in BASELINES]
    out = [f"{len(runs)} runs, {len(conds)} (robot, disturbance) conditions; median IAE [m s] per condition "
           "(**bold**: the lowest; a proposed variant wins a condition when its median is at most every baseline's):\n",
           "| robot | disturbance | runs | " + " | ".join(CONTROLLERS) + " |", "| --- " * (3 + len(CONTROLLERS)) + "|"]
    for c in conds:
        med = np.median(group[c], axis=0)
        cells = [f"**{m:.2f}**" if m == med.min() else f"{m:.2f}" for m in med]
        out.append(f"| {c[0]} | {c[1]} | {len(group[c])} | " + " | ".join(cells) + " |")
    out.append("\nWin rates (95 % bootstrap intervals):\n")
    out.append("| | conditions won (median IAE <= every baseline's) | " +
               " | ".join(f"runs with IAE <= {b}'s" for b in BASELINES) + " |")
    out.append("| --- " * (2 + len(BASELINES)) + "|")
    for p in PROPOSED:
        j = col[p]

        def won(gs: list[np.ndarray]) -> float:
            return float(np.mean([np.median(g[:, j]) <= np.median(g[:, base], axis=0).min() for g in gs]))
        groups = [group[c] for c in conds]
        lo, hi = _bootstrap(won, groups, rng)
        cells = [f"{won(groups):.0%} ({lo:.0%}-{hi:.0%}) of {len(conds)}"]
        allruns = np.concatenate(groups)
        for b in base:
            rate = float(np.mean(allruns[:, j] <= allruns[:, b]))
            lo, hi = _bootstrap(lambda gs: float(np.mean(gs[0][:, j] <= gs[0][:, b])), [allruns], rng)
            cells.append(f"{rate:.0%} ({lo:.0%}-{hi:.0%})")
        out.append(f"| {p} | " + " | ".join(cells) + " |")
    allruns = np.concatenate([group[c] for c in conds])
    a, b = col[PROPOSED[0]], col[PROPOSED[1]]
    lo, hi = _bootstrap(lambda gs: float(np.mean(gs[0][:, a] <= gs[0][:, b])), [allruns], rng)
    out.append(f"\n{PROPOSED[0]}'s IAE <= {PROPOSED[1]}'s in {np.mean(allruns[:, a] <= allruns[:, b]):.0%} "
               f"({lo:.0%}-{hi:.0%}) of the runs; median ratio {np.median(allruns[:, a] / allruns[:, b]):.2f}.")
    for p in PROPOSED:
        j = col[p]
        lost = [f"{c[0]}/{c[1]} (to {CONTROLLERS[base[int(np.argmin(np.median(group[c][:, base], axis=0)))]]})"
                for c in conds if np.median(group[c][:, j]) > np.median(group[c][:, base], axis=0).min()]
        out.append(f"\n{p} loses: " + (", ".join(lost) if lost else "none"))
    return "\n".join(out)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--variations", type=int, default=8, help="robot variations per paper path")
    ap.add_argument("--random", type=int, default=40, help="random-path runs per condition")
    ap.add_argument("--robots", default=",".join(ROBOT_NAMES))
    ap.add_argument("--disturbances", default="none,paper,slip")
    ap.add_argument("--out", help="write the runs as JSON")
    ap.add_argument("--table", nargs="+", help="print the tables of JSON files written by --out (no runs)")
    args = ap.parse_args()
    if args.table:
        runs = [r for f in args.table for r in json.loads(Path(f).read_text())["runs"]]
    else:
        runs = sweep(args.robots.split(","), args.disturbances.split(","), args.variations, args.random)
        if args.out:
            Path(args.out).write_text(json.dumps({"controllers": CONTROLLERS, "runs": runs}, indent=0) + "\n")
    print(tables(runs))


if __name__ == "__main__":
    main()
