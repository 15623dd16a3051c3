#!/usr/bin/env python3
"""Print the README's simulator tables from fresh runs (what `host-tool compare --robot R [--disturbance
none] --json` gives, seed 0), so no figure is typed in: tables 3 and 4 with the paper's numbers in
brackets, the no-disturbance context, the alpha4 sensitivity table (the default robot beside
table2-kpt50), and section IV.B's PID on the lemniscate. Every controller, `proposed` (the improved
one) and `proposed-paper` included.

    .venv/bin/python tools/readme_tables.py        (about 2 min)
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "host"))
from wmrfil.controllers import CONTROLLER_NAMES, PidController  # noqa: E402
from wmrfil.controllers.pid import PidGains  # noqa: E402
from wmrfil.disturbances import parse_disturbance  # noqa: E402
from wmrfil.experiments import CaseResult, Scenario, evaluate, run_case  # noqa: E402
from wmrfil.sim import SimConfig, simulate  # noqa: E402
from wmrfil.paper_results import PAPER_TABLE3, PAPER_TABLE4, paper_name  # noqa: E402
from wmrfil.trajectories import PAPER_PATHS, trajectory_by_name  # noqa: E402

EARLIER = "table2-kpt50"
ORDER = ("pid", "kinematic", "adaptive", "proposed-paper", "proposed")  # the README's row order
assert set(ORDER) == set(CONTROLLER_NAMES)


def cases(robot: str, disturbance: str) -> dict[tuple[str, str], CaseResult]:
    scenario = Scenario(disturbance=parse_disturbance(disturbance), robot_name=robot)
    return {(p, c): run_case(c, trajectory_by_name(p), scenario) for p in PAPER_PATHS for c in ORDER}


def num(v: float, digits: int = 2) -> str:
    return "never" if not np.isfinite(v) else f"{v:.{digits}f}"


def table4(paper: dict[tuple[str, str], CaseResult]) -> list[str]:
    out = ["| path | controller | IAE | ISE | MAE [m] | total control effort |", "| --- | --- | --- | --- | --- | --- |"]
    for p in PAPER_PATHS:
        metrics = {c: paper[(p, c)].metrics for c in ORDER}
        best = {k: min(getattr(m, k) for m in metrics.values()) for k in ("iae", "ise", "mae")}
        for c in ORDER:
            m = metrics[c]
            cells = [num(m.iae), num(m.ise), num(m.mae, 3)]
            cells = [f"**{v}**" if getattr(m, k) == best[k] else v for v, k in zip(cells, ("iae", "ise", "mae"))]
            cells.append(f"{m.control_effort:.1f}")
            ref = PAPER_TABLE4.get((p, paper_name(c)))
            if ref:
                cells = [f"{v} [{r:g}]" for v, r in zip(cells, ref)]
            out.append(f"| {p} | {c} | " + " | ".join(cells) + " |")
    return out


def table3(paper: dict[tuple[str, str], CaseResult]) -> list[str]:
    out = ["| step change (table 3) | controller | overshoot [%] | settling [s] | oscillates |",
           "| --- | --- | --- | --- | --- |"]
    for i, label in enumerate(("35 s (0 to 1)", "65 s (1 to -1)")):
        for c in ORDER:
            st = paper[("step", c)].metrics.steps[i]
            cells = [f"{st.overshoot_pct:.1f}", num(st.settling_time_s, 1), "yes" if st.oscillates else "no"]
            ref = PAPER_TABLE3.get(paper_name(c))
            if ref:
                cells = [f"{v} [{r:g}]" if not isinstance(r, str) else f"{v} [{r}]" for v, r in zip(cells, ref[i])]
            out.append(f"| {label} | {c} | " + " | ".join(cells) + " |")
    return out


def context(none: dict[tuple[str, str], CaseResult]) -> list[str]:
    iae = "; ".join(f"{p} " + " / ".join(f"{none[(p, c)].metrics.iae:.2f}" for c in ORDER) for p in PAPER_PATHS)
    steps = "; ".join(f"{c} " + " and ".join(f"{s.overshoot_pct:.1f} % / {num(s.settling_time_s, 1)} s"
                                             for s in none[("step", c)].metrics.steps) for c in ORDER)
    oscillating = [c for c in ORDER if any(s.oscillates for s in none[("step", c)].metrics.steps)]
    return [f"Without disturbance (`--disturbance none`), IAE ({' / '.join(ORDER)}): {iae}.",
            f"Step changes without disturbance (overshoot / settling): {steps}; oscillating: "
            f"{', '.join(oscillating) if oscillating else 'none'}."]


def sensitivity(runs: dict[tuple[str, str], dict[tuple[str, str], CaseResult]]) -> list[str]:
    out = [f"| path, no disturbance | controller | IAE table2 (alpha4 1.056) | IAE {EARLIER} (alpha4 1.153) | "
           f"final table2 [m] | final {EARLIER} [m] | IAE with the paper's disturbances: table2 / {EARLIER} |",
           "| --- | --- | --- | --- | --- | --- | --- |"]
    for p in PAPER_PATHS:
        for c in ORDER:
            m = {k: v[(p, c)].metrics for k, v in runs.items()}
            out.append(f"| {p} | {c} | {m['table2', 'none'].iae:.2f} | {m[EARLIER, 'none'].iae:.2f} | "
                       f"{m['table2', 'none'].final_error_m:.3f} | {m[EARLIER, 'none'].final_error_m:.3f} | "
                       f"{m['table2', 'paper'].iae:.2f} / {m[EARLIER, 'paper'].iae:.2f} |")
    return out


def section_iv_b() -> list[str]:
    """The PID (published gains; ki = +0.253 and the literal -0.253) on the lemniscate, 30 s."""
    out = ["| PID on the lemniscate (30 s) | IAE | ISE | MAE | max error |", "| --- | --- | --- | --- | --- |"]
    path = trajectory_by_name("lemniscate")
    for label, dist, ki in (("no uncertainty", "none", 0.253), ("delta_x, delta_y of section IV.B", "kinematic", 0.253),
                            ("delta_x, delta_y, literal ki = -0.253", "kinematic", -0.253)):
        sc = Scenario(disturbance=parse_disturbance(dist))
        nominal = sc.nominal_robot()
        sim = simulate(SimConfig(path, sc.true_robot(), nominal, sc.plant, sc.disturbance, seed=sc.seed),
                       PidController(nominal.a, nominal.limits, PidGains(ki=ki)))
        m = evaluate(sim, path)
        out.append(f"| {label} | {m.iae:.2f} | {m.ise:.2f} | {m.mae:.3f} m | {m.max_error_m:.2f} m |")
    return out


def main() -> None:
    runs = {(r, d): cases(r, d) for r in ("table2", EARLIER) for d in ("paper", "none")}
    default_paper, default_none = runs[("table2", "paper")], runs[("table2", "none")]
    print("\n".join(table4(default_paper) + [""] + table3(default_paper) + [""] + context(default_none) + [""]
                    + sensitivity(runs) + [""] + section_iv_b()))


if __name__ == "__main__":
    main()
