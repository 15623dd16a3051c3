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


def main() -> int:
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
