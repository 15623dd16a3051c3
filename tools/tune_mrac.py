#!/usr/bin/env python3
"""Tune the proposed controller's MRAC on the comparison's own objective (as tools/tune_baselines.py
tunes the baselines): the mean over the paper's four paths, and over two scenarios (the paper's
disturbance as `host-tool compare` runs it, and none), of the MAE of the distance error.

Searched on a grid (the objective is not smooth: saturation switches on and off): the reference
model's bandwidth K_lqr (lqr_q = K_lqr^2, lqr_r = 1) and the adaptation rate gamma = gamma_w =
gamma_r. Fixed: sigma-modification with sigma = 0.02 1/s (bounded under noise, small bias in the
matched case: tests/controller/test_mrac.py), regressor normalisation and hedging on, the
committed gain network. The default is the robust pick: the grid point whose worst value over itself
and its grid neighbours is lowest (the surface is rough, and a sharp optimum tuned on the benchmark
would be luck). Prints the table; docs/controller.md records the run.
Usage: PYTHONPATH=host tools/tune_mrac.py

`--improved --robot R [--write]` tunes the improved controller (`proposed`: the robot's own
network, ProposedOptions()) for one robot with the effort the baselines got per robot
(tools/tune_baselines.py --robot R --quick: a 3 x 3 grid, then 15 Nelder-Mead evaluations from its
best point, on the same objective, the robot's nominal model): the grid is K_lqr x gamma in
{1, 2, 4} x {2, 5, 10} at the 2 cm dead zone, the polish moves (log K_lqr, log gamma, dead zone)
from the grid's best inside K_lqr [0.5, 6], gamma [0.5, 10] (protocol mrac_gamma's envelope) and
dead zone [0, 0.1] m. `--write` stores the result as models/R/mrac.json (controllers.improved_tuning).
The objective is computed on the batched kernel (batch_sim.run_batch, held to sim.simulate to
1e-9), both scenarios in one batch.
"""
from __future__ import annotations

import itertools
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "host"))

from wmrfil.controllers.mrac import MracGains  # noqa: E402
from wmrfil.controllers.proposed import ProposedController, load_gain_model  # noqa: E402
from wmrfil.disturbances import parse_disturbance  # noqa: E402
from wmrfil.experiments import Scenario, evaluate  # noqa: E402
from wmrfil.sim import SimConfig, simulate  # noqa: E402
from wmrfil.trajectories import PAPER_PATHS, trajectory_by_name  # noqa: E402


def mean_mae(gains: MracGains, scenarios: list[Scenario]) -> tuple[float, list[float]]:
    model = load_gain_model()
    per: list[float] = []
    for scenario in scenarios:
        nominal, true = scenario.nominal_robot(), scenario.true_robot()
        for name in PAPER_PATHS:
            traj = trajectory_by_name(name)
            sim = simulate(SimConfig(traj, true, nominal, scenario.plant, scenario.disturbance, seed=scenario.seed),
                           ProposedController(nominal.a, nominal.limits, model, gains))
            mae = evaluate(sim, traj).mae
            per.append(mae if np.isfinite(mae) else 1e3)
    return float(np.mean(per)), per


def improved_objective(robot: str, k: float, gamma: float, dead_zone: float) -> tuple[float, list[float]]:
    """The baselines' objective for `proposed` on robot R with these MRAC gains and dead zone:
    per path one batch of two runs (the paper's disturbance, none) on R's nominal model."""
    from dataclasses import replace
    from wmrfil.batch_sim import BatchPlant, run_batch
    from wmrfil.controllers import make_improved
    from wmrfil.controllers.proposed import ProposedController
    from wmrfil.model import PlantKind, robot_by_name
    from wmrfil.protocol.messages import CONTROL_PERIOD_S
    nominal = robot_by_name(robot)
    dists = [parse_disturbance("paper"), parse_disturbance("none")]
    base = make_improved(nominal)
    maes: list[list[float]] = [[], []]
    for name in PAPER_PATHS:
        traj = trajectory_by_name(name)
        steps = int(round(traj.default_duration / CONTROL_PERIOD_S))
        ctrl = ProposedController(nominal.a, nominal.limits, base.gain_model,
                                  MracGains(lqr_q=(k * k, k * k), gamma_w=gamma, gamma_r=gamma),
                                  options=replace(base.options, dead_zone_m=dead_zone))
        res = run_batch(ctrl, traj.sample(np.arange(steps + 1) * CONTROL_PERIOD_S),
                        BatchPlant.of(PlantKind.DYNAMIC, [nominal, nominal], dists), nominal.limits, steps,
                        CONTROL_PERIOD_S)
        mae = np.abs(res.error[:-1]).mean(0)
        for j in range(2):
            maes[j].append(float(mae[j]) if np.isfinite(mae[j]) else 1e3)
    per = maes[0] + maes[1]
    return float(np.mean(per)), per


def tune_improved(robot: str, write: bool) -> int:
    import json
    from scipy.optimize import minimize
    from wmrfil.controllers import MRAC_FILE
    from wmrfil.controllers.proposed import robot_model_dir
    t0 = time.perf_counter()
    low, high = np.array([0.5, 0.5, 0.0]), np.array([6.0, 10.0, 0.1])
    evaluations = 0

    def cost(x: np.ndarray) -> float:
        nonlocal evaluations
        evaluations += 1
        k, g = np.exp(np.clip(x[:2], np.log(low[:2]), np.log(high[:2])))
        dz = float(np.clip(x[2], low[2], high[2]))
        return improved_objective(robot, float(k), float(g), dz)[0]

    print(f"{robot}: K_lqr  gamma  dead zone  objective")
    scored = []
    for k, g in itertools.product((1.0, 2.0, 4.0), (2.0, 5.0, 10.0)):
        c = cost(np.array([np.log(k), np.log(g), 0.02]))
        scored.append((c, k, g))
        print(f"{robot}: {k:5.2f}  {g:5.2f}  0.020  {c:.4f}", flush=True)
    best_c, bk, bg = min(scored)
    x0 = np.array([np.log(bk), np.log(bg), 0.02])
    # the simplex's first steps: a factor 1.5 in K_lqr and gamma, 1 cm in the dead zone
    simplex = np.array([x0, x0 + [np.log(1.5), 0, 0], x0 + [0, np.log(1.5), 0], x0 + [0, 0, 0.01]])
    res = minimize(cost, x0, method="Nelder-Mead", options={"maxfev": 15, "initial_simplex": simplex})
    k, g = np.exp(np.clip(res.x[:2], np.log(low[:2]), np.log(high[:2])))
    dz = float(np.clip(res.x[2], low[2], high[2]))
    default = improved_objective(robot, 2.0, 5.0, 0.02)[0]
    print(f"{robot}: grid best {best_c:.4f} at K_lqr {bk:g}, gamma {bg:g}; polished {res.fun:.4f} at K_lqr {k:.3f}, "
          f"gamma {g:.3f}, dead zone {dz:.4f} m; the defaults (2, 5, 0.02) {default:.4f} "
          f"({time.perf_counter() - t0:.0f} s, {evaluations} evaluations)", flush=True)
    if write:
        out = robot_model_dir(robot) / MRAC_FILE
        out.write_text(json.dumps({"k_lqr": round(float(k), 3), "gamma": round(float(g), 3),
                                   "dead_zone_m": round(dz, 4), "objective": round(float(res.fun), 4),
                                   "objective_at_defaults": round(default, 4),
                                   "tuned_by": f"tools/tune_mrac.py --improved --robot {robot}"}, indent=1) + "\n")
        print(f"wrote {out}")
    return 0


def main() -> int:
    import argparse
    ap = argparse.ArgumentParser()
    ap.add_argument("--improved", action="store_true", help="tune `proposed` for one robot (--robot)")
    ap.add_argument("--robot", default="table2")
    ap.add_argument("--write", action="store_true")
    args = ap.parse_args()
    if args.improved:
        return tune_improved(args.robot, args.write)
    scenarios = [Scenario(disturbance=parse_disturbance("paper")), Scenario()]
    t0 = time.perf_counter()
    rows = []
    ks, gammas = (0.5, 1.0, 2.0, 3.0), (2.0, 5.0, 10.0, 20.0)
    print("K_lqr  gamma  objective   MAE per path (paper: circle lemniscate line step | none: ...)")
    for k, gamma in itertools.product(ks, gammas):
        gains = MracGains(lqr_q=(k * k, k * k), gamma_w=gamma, gamma_r=gamma)
        score, per = mean_mae(gains, scenarios)
        rows.append((score, k, gamma))
        print(f"{k:5.1f}  {gamma:5.1f}  {score:9.4f}   " + " ".join(f"{v:.3f}" for v in per), flush=True)
    best = min(rows)
    score = {(k, g): v for v, k, g in rows}

    def worst_around(i: int, j: int) -> float:
        near = [(i, j), (i - 1, j), (i + 1, j), (i, j - 1), (i, j + 1)]
        return max(score[(ks[a], gammas[b])] for a, b in near if 0 <= a < len(ks) and 0 <= b < len(gammas))

    robust = min((worst_around(i, j), ks[i], gammas[j]) for i in range(len(ks)) for j in range(len(gammas)))
    print(f"best: K_lqr = {best[1]:g}, gamma = {best[2]:g}, objective {best[0]:.4f}")
    print(f"robust: K_lqr = {robust[1]:g}, gamma = {robust[2]:g}, objective {score[robust[1:]]:.4f}, worst "
          f"with its neighbours {robust[0]:.4f} ({time.perf_counter() - t0:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
