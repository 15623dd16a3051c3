#!/usr/bin/env python3
"""The experiments behind docs/controller.md's diagnosis of the paper-faithful proposed controller.

    .venv/bin/python tools/diagnose_controller.py [E1 E2 E3]      (about 2 min for all three)

E1  why the MRAC adds error on a well-modelled robot: the paper's controller with one MRAC
    ingredient changed at a time, no disturbance, and where its adaptation happens.
E2  why the PID wins under the paper's lateral disturbance: the correction each controller
    commands, and the IAE of the law (with and without the MRAC) as the saturation lx grows.
E3  where the gain network can matter: the IAE for constant gains k at three saturations.
Every figure is a fresh run of wmrfil.sim (dynamic plant, seed 0, the committed gain network).
"""
from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "host"))
from wmrfil.controllers import make_controller  # noqa: E402
from wmrfil.controllers.base import Controller  # noqa: E402
from wmrfil.controllers.mrac import MracGains  # noqa: E402
from wmrfil.controllers.proposed import FixedGains, ProposedController, ProposedOptions, load_gain_model  # noqa: E402
from wmrfil.disturbances import parse_disturbance  # noqa: E402
from wmrfil.experiments import Scenario, evaluate  # noqa: E402
from wmrfil.model import RobotParams  # noqa: E402
from wmrfil.sim import SimConfig, SimResult, simulate  # noqa: E402
from wmrfil.trajectories import trajectory_by_name  # noqa: E402

Factory = Callable[[RobotParams], Controller]
PAPER = ProposedOptions.paper()


@dataclass
class Run:
    iae: float
    sim: SimResult
    a: float  # the robot's point-of-interest distance


def run(robot: str, disturbance: str, path: str, factory: Factory) -> Run:
    sc = Scenario(disturbance=parse_disturbance(disturbance), robot_name=robot)
    nominal, trajectory = sc.nominal_robot(), trajectory_by_name(path)
    sim = simulate(SimConfig(trajectory=trajectory, robot=sc.true_robot(), nominal=nominal,
                             disturbance=sc.disturbance), factory(nominal))
    return Run(evaluate(sim, trajectory).iae, sim, nominal.a)


def proposed(gains: object = None, mrac: MracGains | None = None, use_mrac: bool = True,
             lx: float | None = None) -> Factory:
    model = load_gain_model() if gains is None else gains
    return lambda n: ProposedController(n.a, n.limits, model, mrac, use_mrac, lx, lx, PAPER)  # type: ignore[arg-type]


def baseline(name: str) -> Factory:
    return lambda n: make_controller(name, n)


def saturated_fraction(r: Run, lx: float) -> float:
    """Share of control periods in which eq. 41's tanh is past its knee (k |e| > l on an axis)."""
    sim = r.sim
    x_e = sim.reference.x_ref[:-1, None] - sim.measured[:, :, 0]
    y_e = sim.reference.y_ref[:-1, None] - sim.measured[:, :, 1]
    kx, ky = sim.diagnostics["kx"], sim.diagnostics["ky"]
    return float(np.mean((np.abs(kx * x_e) > lx) | (np.abs(ky * y_e) > lx)))


def e1() -> None:
    print("E1: the paper's controller, one MRAC ingredient changed at a time; no disturbance; IAE [m s]")
    print("    (NN only = the gain network's law without the MRAC; K = K_lqr of the reference model [1/s])")
    variants: dict[str, Factory] = {
        "NN only (no MRAC)": proposed(use_mrac=False),
        "paper (K 2, gamma 5, sigma, hedge)": proposed(),
        "K 1": proposed(mrac=MracGains(lqr_q=(1.0, 1.0))),
        "K 4": proposed(mrac=MracGains(lqr_q=(16.0, 16.0))),
        "hedge off": proposed(mrac=MracGains(hedge=False)),
        "sigma off": proposed(mrac=MracGains(modification="off")),
        "gamma 1": proposed(mrac=MracGains(gamma_w=1.0, gamma_r=1.0)),
    }
    robots = ("pioneer3dx", "khepera3", "table2")
    paths = ("line", "circle")
    print(f"{'':36s}" + "".join(f"{r[:9] + ' ' + p:>18s}" for r in robots for p in paths))
    for name, factory in variants.items():
        print(f"{name:36s}" + "".join(f"{run(r, 'none', p, factory).iae:18.2f}" for r in robots for p in paths))
    print("\n    where the paper's MRAC adapts (pioneer3dx, no disturbance): share of periods with the law")
    print("    saturated, share of the beta change |d beta| made in them, mean |e| = |h - h_m| [m], final |beta|")
    for p in ("line", "circle", "step"):
        r = run("pioneer3dx", "none", p, proposed())
        d = r.sim.diagnostics
        x_e = r.sim.reference.x_ref[:-1, None] - r.sim.measured[:, :, 0]
        y_e = r.sim.reference.y_ref[:-1, None] - r.sim.measured[:, :, 1]
        sat = ((np.abs(d["kx"] * x_e) > 0.1) | (np.abs(d["ky"] * y_e) > 0.1))[:, 0]
        dbeta = np.abs(np.diff(d["beta_norm"][:, 0], prepend=0.0))
        share = dbeta[sat].sum() / max(dbeta.sum(), 1e-12)
        print(f"    {p:8s} saturated {sat.mean():5.1%}  beta change there {share:5.1%}  mean |e| "
              f"{np.mean(d['mrac_error']):.3f}  final |beta| {d['beta_norm'][-1, 0]:.3f}")


def e2() -> None:
    print("\nE2: under the paper's disturbance (lateral 1.5 sin t m/s on h); IAE [m s]")
    print("    the lateral velocity h can make is a w_max (0.35 m/s for these robots); eq. 41 asks at most lx")
    for robot in ("pioneer3dx", "khepera3"):
        for p in ("line", "lemniscate"):
            pid = run(robot, "paper", p, baseline("pid"))
            corr = pid_correction(pid)
            print(f"  {robot} {p}: PID {pid.iae:.2f}; its correction |v - h_ref'| exceeds 0.1 m/s in "
                  f"{np.mean(corr > 0.1):.0%} of periods (median {np.median(corr):.2f} m/s)")
            row = []
            for lx in (0.1, 0.2, 0.35, 0.7, 1.0):
                alone = run(robot, "paper", p, proposed(use_mrac=False, lx=lx)).iae
                both = run(robot, "paper", p, proposed(lx=lx)).iae
                row.append(f"lx {lx:g}: {alone:.2f} / {both:.2f}")
            print("    NN law alone / with MRAC   " + "   ".join(row))


def pid_correction(r: Run) -> np.ndarray:
    """|world velocity of h the PID asked for - the reference velocity| per period."""
    sim = r.sim
    u, w, psi = sim.commands[:, 0, 0], sim.commands[:, 0, 1], sim.states[:-1, 0, 2]
    vx, vy = u * np.cos(psi) - r.a * w * np.sin(psi), u * np.sin(psi) + r.a * w * np.cos(psi)
    return np.hypot(vx - sim.reference.x_ref_dot[:-1], vy - sim.reference.y_ref_dot[:-1])


def e3() -> None:
    print("\nE3: constant gains k = kx = ky instead of the network, no MRAC; IAE [m s] (share of periods"
          " saturated)")
    for robot, dist, p in (("pioneer3dx", "none", "circle"), ("pioneer3dx", "none", "line"),
                           ("khepera3", "none", "circle"), ("pioneer3dx", "paper", "line")):
        print(f"  {robot} {dist} {p}")
        for lx in (0.1, 0.35, 1.0):
            cells = []
            for k in (0.3, 1.0, 3.0, 10.0):
                r = run(robot, dist, p, proposed(FixedGains(k, k), use_mrac=False, lx=lx))
                cells.append(f"k {k:g}: {r.iae:6.2f} ({saturated_fraction(r, lx):4.0%})")
            print(f"    lx {lx:4g}  " + "  ".join(cells))


if __name__ == "__main__":
    chosen = sys.argv[1:] or ["E1", "E2", "E3"]
    for name in chosen:
        {"E1": e1, "E2": e2, "E3": e3}[name.upper()]()
