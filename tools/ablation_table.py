#!/usr/bin/env python3
"""docs/controller.md's ablation table from `host-tool sweep examples/sweep/ablation.toml`'s results:
per variant (controllers.ABLATIONS, one deviation of `proposed` turned back), the (robot,
disturbance) conditions won against the three baselines (all, and per disturbance), its win rates
against each baseline over the paired runs, and the share of runs `proposed` beats it in.

    tools/ablation_table.py ablation-results.csv
"""
from __future__ import annotations

import csv
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "host"))
from wmrfil.controllers import ABLATIONS  # noqa: E402
from wmrfil.sweep.stats import conditions_won  # noqa: E402

BASELINES = ("pid", "kinematic", "adaptive")


def paired_rate(rows: list[dict[str, str]], mine: str, other: str) -> float:
    runs: dict[tuple[str, ...], dict[str, float]] = defaultdict(dict)
    for r in rows:
        runs[(r["robot"], r["seed"], r["path"], r["disturbance"], r["variation"])][r["controller"]] = float(r["iae"])
    pairs = [(v[mine], v[other]) for v in runs.values() if mine in v and other in v]
    return float(np.mean([1.0 if a < b else 0.5 if a == b else 0.0 for a, b in pairs]))


def main() -> None:
    with open(sys.argv[1]) as f:
        rows = list(csv.DictReader(f))
    present = sorted({r["controller"] for r in rows})
    variants = [c for c in ("proposed", "proposed-paper", *ABLATIONS) if c in present]
    controllers = (*BASELINES, *variants)
    medians, won = conditions_won(rows, tuple(variants), controllers, False, np.random.default_rng(0))
    print("| controller | what is turned back | conditions won (95 % CI) | none / paper / slip | "
          "runs with lower IAE than pid / kinematic / adaptive | runs where `proposed` is lower |")
    print("| --- | --- | --- | --- | --- | --- |")
    for v in variants:
        w = next(x for x in won if x.proposed == v)
        by: dict[str, list[int]] = defaultdict(lambda: [0, 0])
        for c in medians:
            d = c.condition.split(", ")[-1]
            by[d][0] += int(c.won[v])
            by[d][1] += 1
        rates = " / ".join(f"{100 * paired_rate(rows, v, b):.1f} %" for b in BASELINES)
        versus = "" if v == "proposed" else f"{100 * paired_rate(rows, 'proposed', v):.1f} %"
        what = {"proposed": "nothing (the improved controller)", "proposed-paper": "everything (the paper's)"}.get(
            v, ABLATIONS.get(v, ""))
        print(f"| {v} | {what} | {w.won} of {w.conditions} ({100 * w.low:.0f}-{100 * w.high:.0f} %) | "
              f"{' / '.join(str(by[d][0]) for d in ('none', 'paper', 'slip'))} | {rates} | {versus} |")
    print()
    for v in variants:
        w = next(x for x in won if x.proposed == v)
        if w.lost:
            print(f"{v} loses: {', '.join(w.lost)}")


if __name__ == "__main__":
    main()
