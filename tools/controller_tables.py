#!/usr/bin/env python3
"""Print docs/controller.md's result tables (tables 3 and 4 beside the paper, the no-disturbance
context, the ablation) from fresh runs, so no figure is typed in.

    PYTHONPATH=host .venv/bin/python tools/controller_tables.py [ROLLOUT_MODEL.onnx]

The rollout-mode row needs a model trained with `host-tool train --mode rollout --epochs 20
--out DIR` (seed 0 reproduces the one in docs/controller.md); without it the row is left out.
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "host"))
from wmrfil.controllers.proposed import ProposedController, load_gain_model  # noqa: E402
from wmrfil.experiments import Scenario, evaluate, run_case  # noqa: E402
from wmrfil.sim import SimConfig, simulate  # noqa: E402
from wmrfil.disturbances import parse_disturbance  # noqa: E402
from wmrfil.trajectories import trajectory_by_name, PAPER_PATHS  # noqa: E402
from wmrfil.controllers import CONTROLLER_NAMES  # noqa: E402

from wmrfil.paper_results import PAPER_TABLE3 as PAPER3, PAPER_TABLE4 as PAPER4  # noqa: E402
NAMES = {"pid": "PID", "kinematic": "kinematic", "adaptive": "adaptive", "proposed": "proposed",
         "proposed-paper": "proposed-paper"}

def f(v: float, d: int) -> str:
    return "never" if not np.isfinite(v) else f"{v:.{d}f}"

def g(v: float) -> str:
    return f"{v:.4g}" if abs(v) < 1000 else f"{v:.0f}"

def cases(dist: str) -> dict:
    sc = Scenario(disturbance=parse_disturbance(dist))
    return {(p, c): run_case(c, trajectory_by_name(p), sc) for p in PAPER_PATHS for c in CONTROLLER_NAMES}

paper, none = cases("paper"), cases("none")
out = []
out.append("Table 3, step path (eq. 47):\n")
out.append("| | PID | kinematic | adaptive dynamic | proposed | proposed-paper |\n| --- | --- | --- | --- | --- | --- |")
for i, lab in enumerate(("(a)", "(b)")):
    at = "35" if i == 0 else "65"
    rows = {"overshoot": [], "settling": [], "osc": []}
    for c in CONTROLLER_NAMES:
        st = paper[("step", c)].metrics.steps[i]
        pp = PAPER3.get("proposed" if c.startswith("proposed") else c)
        rows["overshoot"].append(f"{st.overshoot_pct:.1f}" + (f" [{pp[i][0]}]" if pp else ""))
        rows["settling"].append(f(st.settling_time_s, 1) + (f" [{pp[i][1]}]" if pp else ""))
        rows["osc"].append(("yes" if st.oscillates else "no") + (f" [{pp[i][2]}]" if pp else ""))
    out.append(f"| {lab} overshoot at {at} s [%] | " + " | ".join(rows["overshoot"]) + " |")
    out.append(f"| {lab} settling time [s] | " + " | ".join(rows["settling"]) + " |")
    out.append(f"| {lab} oscillations | " + " | ".join(rows["osc"]) + " |")
out.append("\nTable 4 (IAE, ISE, MAE in m s, m^2 s, m; total control effort sum (|u| + |w|) Ts):\n")
out.append("| path | controller | IAE | ISE | MAE | effort |\n| --- | --- | --- | --- | --- | --- |")
for p in PAPER_PATHS:
    for j, c in enumerate(CONTROLLER_NAMES):
        m = paper[(p, c)].metrics
        pp = PAPER4.get((p, "proposed" if c.startswith("proposed") else c))
        cells = [g(m.iae), g(m.ise), f"{m.mae:.3f}", f"{m.control_effort:.1f}"]
        if pp:
            cells = [f"{a} [{b}]" for a, b in zip(cells, pp)]
        out.append(f"| {p if j == 0 else ''} | {NAMES[c]} | " + " | ".join(cells) + " |")
out.append("\nWithout disturbance (`host-tool compare --disturbance none`), for context (IAE; effort):\n")
out.append("| path | PID | kinematic | adaptive | proposed | proposed-paper | proposed effort (PID) |\n"
           "| --- | --- | --- | --- | --- | --- | --- |")
for p in PAPER_PATHS:
    out.append(f"| {p} | " + " | ".join(g(none[(p, c)].metrics.iae) for c in CONTROLLER_NAMES)
               + f" | {none[(p, 'proposed')].metrics.control_effort:.1f} ({none[(p, 'pid')].metrics.control_effort:.1f}) |")
st = {c: none[("step", c)].metrics.steps for c in CONTROLLER_NAMES}
out.append("\nStep, no disturbance (overshoot % / settling s / oscillates, first and second step): " + "; ".join(
    f"{NAMES[c]} " + ", ".join(f"{s.overshoot_pct:.1f} % / {f(s.settling_time_s, 1)} s / {'yes' if s.oscillates else 'no'}" for s in st[c])
    for c in CONTROLLER_NAMES) + ".")

class Fixed:
    """A gain model that always answers the same (kx, ky)."""

    def __init__(self, k: float) -> None:
        self.k = k

    def forward(self, x: np.ndarray) -> np.ndarray:
        return np.full((len(x), 2), self.k)
models = {"search": load_gain_model()}
if len(sys.argv) > 1:
    models["rollout"] = load_gain_model(sys.argv[1])
variants = [("NN + MRAC (proposed)", dict(gain_model=models["search"])), ("NN, no MRAC", dict(gain_model=models["search"], use_mrac=False)),
            ("fixed k = 0.1 + MRAC", dict(gain_model=Fixed(0.1))), ("fixed k = 5 + MRAC", dict(gain_model=Fixed(5.0))),
            *([("rollout-mode NN + MRAC", dict(gain_model=models["rollout"]))] if "rollout" in models else [])]
out.append("\nAblation (IAE; \"NN\" = the committed search-mode model; in brackets the mean kx / ky it chose):\n")
out.append("| | circle | lemniscate | line | step |\n| --- | --- | --- | --- | --- |")
for dist in ("none", "paper"):
    sc = Scenario(disturbance=parse_disturbance(dist))
    nom = sc.nominal_robot()
    for name, kw in variants:
        cells = []
        for p in PAPER_PATHS:
            tr = trajectory_by_name(p)
            s = simulate(SimConfig(trajectory=tr, robot=sc.true_robot(), nominal=nom, disturbance=sc.disturbance),
                         ProposedController(nom.a, nom.limits, **kw))
            cell = g(evaluate(s, tr).iae)
            if name.startswith("NN + MRAC"):
                cell += f" ({np.mean(s.diagnostics['kx']):.1f} / {np.mean(s.diagnostics['ky']):.1f})"
            cells.append(cell)
        out.append(f"| {dist}: {name} | " + " | ".join(cells) + " |")
print("\n".join(out))
