#!/usr/bin/env python3
"""Tune the baselines on the comparison's own objective, so none is handicapped.

Objective: the mean over the paper's four paths, and over two scenarios, of the MAE of the
distance error. The scenarios are the one `host-tool compare` runs (dynamic plant, table-2 robot,
the paper's disturbances, seed 0) and the same without disturbance: tuned on the disturbed one
alone, the kinematic law's gains run to their bound (its correction saturates at lx = 0.1 m/s,
far below the 1.5 m/s disturbance, whatever the gain), which helps nowhere else.
Search: a coarse log grid, then Nelder-Mead (scipy) from the best point, within bounds.
The PID keeps the paper's gains (they are its definition in section IV.B).
Prints the gains; docs/baselines.md records the run and the defaults in controllers/ use them.
Usage: tools/tune_baselines.py [--disturbance paper] [--robot table2] [--quick] [--scan]
--scan prints docs/baselines.md's kx = ky table instead (the objective per scenario, and at the
documented defaults) and does not search.
"""
from __future__ import annotations

import argparse
import itertools
import json
import time

import numpy as np
from scipy.optimize import minimize

from wmrfil.controllers import BASELINE_FILE, AdaptiveDynamicController, AdaptiveDynamicGains, KinematicController, KinematicGains
from wmrfil.controllers.proposed import robot_model_dir
from wmrfil.disturbances import parse_disturbance
from wmrfil.experiments import Scenario, evaluate
from wmrfil.model import PlantKind
from wmrfil.sim import SimConfig, simulate
from wmrfil.trajectories import PAPER_PATHS, trajectory_by_name


def objective(make, scenarios: list[Scenario]) -> float:
    return float(np.mean([_objective(make, s) for s in scenarios]))


def _objective(make, scenario: Scenario) -> float:
    nominal, true = scenario.nominal_robot(), scenario.true_robot()
    maes = []
    for name in PAPER_PATHS:
        traj = trajectory_by_name(name)
        sim = simulate(SimConfig(traj, true, nominal, scenario.plant, scenario.disturbance, seed=scenario.seed),
                       make(nominal))
        mae = evaluate(sim, traj).mae
        maes.append(mae if np.isfinite(mae) else 1e3)
    return float(np.mean(maes))


def tune(label: str, build, grid: list[tuple[float, ...]], low: np.ndarray, high: np.ndarray, scenario: list[Scenario],
         maxfev: int) -> np.ndarray:
    def cost(logp: np.ndarray) -> float:
        p = np.exp(np.clip(logp, np.log(low), np.log(high)))
        return objective(lambda nominal: build(nominal, p), scenario)

    t0 = time.perf_counter()
    scored = [(cost(np.log(np.array(g))), g) for g in grid]
    best_cost, best = min(scored)
    res = minimize(cost, np.log(np.array(best)), method="Nelder-Mead", options={"maxfev": maxfev, "xatol": 0.02})
    p = np.exp(np.clip(res.x, np.log(low), np.log(high)))
    print(f"{label}: grid best {best_cost:.4f} at {np.round(best, 3).tolist()}; polished {res.fun:.4f} at "
          f"{np.round(p, 3).tolist()} ({time.perf_counter() - t0:.0f} s, {len(grid) + res.nfev} evaluations)")
    return p


def scan(robot: str, scenario: list[Scenario]) -> None:
    plants = {"nominal": [scenario[1]], "paper disturbance": [scenario[0]],
              "kinematic plant": [Scenario(plant=PlantKind.KINEMATIC, robot_name=robot)]}
    print("| kx, ky | " + " | ".join(plants) + " | objective (nominal and disturbed) |\n| --- |" + " --- |" * (len(plants) + 1))
    defaults = KinematicGains()
    for kx, ky in ((0.1, 0.1), (1.0, 1.0), (3.0, 3.0), (5.0, 5.0), (defaults.kx, defaults.ky)):
        make = lambda nominal: KinematicController(nominal.a, KinematicGains(kx=kx, ky=ky))  # noqa: E731
        cells = [f"{objective(make, s):.3f}" for s in plants.values()]
        print(f"| {kx:g}, {ky:g} | " + " | ".join(cells) + f" | {objective(make, scenario):.4f} |", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--disturbance", default="paper")
    ap.add_argument("--quick", action="store_true", help="smaller grid and polish")
    ap.add_argument("--robot", default="table2", help="the robot to tune for (issue 18: the same effort per robot)")
    ap.add_argument("--write", action="store_true", help="write models/ROBOT/baselines.json (not for table2, whose "
                    "tuning is the documented default)")
    ap.add_argument("--scan", action="store_true", help="the kinematic law's objective per scenario for kx = ky")
    args = ap.parse_args()
    scenario = [Scenario(disturbance=parse_disturbance(args.disturbance), robot_name=args.robot),
                Scenario(robot_name=args.robot)]
    if args.scan:
        scan(args.robot, scenario)
        return
    ks = [0.1, 0.5, 2.0] if args.quick else [0.1, 0.3, 1.0, 3.0]
    fev = 15 if args.quick else 40
    kin = tune("kinematic (kx, ky)",
               lambda nominal, p: KinematicController(nominal.a, KinematicGains(kx=p[0], ky=p[1])),
               list(itertools.product(ks, ks)), np.array([0.02, 0.02]), np.array([5.0, 5.0]), scenario, fev)
    # The adaptive controller keeps the kinematic law's gains (so the comparison isolates its
    # dynamic compensation) and Martins' k_u = k_w = 4: freed, the search takes them to about 9,
    # where the inner velocity loop (k Ts ~ 0.9 at 10 Hz) chatters visibly. Only gamma's scale is searched.
    adaptive = tune("adaptive (gamma_scale; kx, ky as above, k_u = k_w = 4)",
         lambda nominal, p: AdaptiveDynamicController(
             nominal.a, nominal.alpha, nominal.limits, KinematicGains(kx=kin[0], ky=kin[1]),
             AdaptiveDynamicGains(gamma_scale=p[0])),
         [(0.1,), (0.3,), (1.0,), (3.0,)], np.array([0.001]), np.array([10.0]), scenario, fev)
    if args.write:  # what make_controller then uses for this robot (controllers.baseline_tuning)
        out = robot_model_dir(args.robot)
        out.mkdir(parents=True, exist_ok=True)
        (out / BASELINE_FILE).write_text(json.dumps(
            {"kinematic": {"kx": round(float(kin[0]), 3), "ky": round(float(kin[1]), 3)},
             "adaptive": {"gamma_scale": round(float(adaptive[0]), 3)},
             "tuned_by": f"tools/tune_baselines.py --robot {args.robot}" + (" --quick" if args.quick else "")},
            indent=1) + "\n")
        print(f"wrote {out / BASELINE_FILE}")

if __name__ == "__main__":
    main()
