#!/usr/bin/env python3
"""From a `host-tool sweep` results file: the README's "Where it loses" figures for several robots
and proposed controllers: (1) the conditions won over the paper's four paths alone (the sweep's own
statistic, sweep/stats.conditions_won, on those rows), (2) the (robot, disturbance, path) groups
(the random paths together) where a proposed controller's median IAE is above the best baseline's.

    tools/sweep_groups.py RESULTS.csv --proposed proposed,proposed-paper --baselines pid,kinematic,adaptive
"""
from __future__ import annotations

import argparse
import csv
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "host"))
from wmrfil.sweep.stats import conditions_won  # noqa: E402

PAPER = ("circle", "lemniscate", "line", "step")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("results", type=Path)
    ap.add_argument("--proposed", default="proposed,proposed-paper")
    ap.add_argument("--baselines", default="pid,kinematic,adaptive")
    args = ap.parse_args()
    proposed, baselines = tuple(args.proposed.split(",")), tuple(args.baselines.split(","))
    controllers = (*baselines, *proposed)
    with args.results.open() as f:
        rows = [r for r in csv.DictReader(f) if r["controller"] in controllers]
    medians, won_all = conditions_won(rows, proposed, controllers, False, np.random.default_rng(0))
    print("conditions won, all paths, by disturbance (of the robots):")
    for p in proposed:
        by: dict[str, list[int]] = defaultdict(lambda: [0, 0])
        for c in medians:
            dist = c.condition.split(", ")[-1]
            by[dist][0] += int(c.won[p])
            by[dist][1] += 1
        total = next(w for w in won_all if w.proposed == p)
        print(f"  {p}: {total.won} of {total.conditions} ({total.low:.0%}-{total.high:.0%}); "
              + "; ".join(f"{d} {a} of {b}" for d, (a, b) in sorted(by.items())))
    paper = [r for r in rows if r["path"] in PAPER]
    _, won = conditions_won(paper, proposed, controllers, False, np.random.default_rng(0))
    print("paper's four paths alone:")
    for w in won:
        print(f"  {w.proposed}: {w.won} of {w.conditions} ({w.low:.0%}-{w.high:.0%}); lost: {', '.join(w.lost) or 'none'}")
    groups: dict[tuple[str, str, str], dict[str, list[float]]] = defaultdict(lambda: defaultdict(list))
    for r in rows:
        path = "random" if r["path"].startswith("random") else r["path"]
        groups[(r["robot"], r["disturbance"], path)][r["controller"]].append(float(r["iae"]))
    print("groups lost (median above the best baseline's):")
    for p in proposed:
        lost = []
        for key, by in sorted(groups.items()):
            med = {c: float(np.median(v)) for c, v in by.items()}
            best = min(baselines, key=lambda b: med[b])
            if med[p] > med[best]:
                lost.append(f"{'/'.join(key)} {med[p]:.2f} vs {best} {med[best]:.2f}")
        by_path = defaultdict(int)
        for item in lost:
            by_path[item.split(" ")[0].split("/")[2]] += 1
        print(f"  {p}: {len(lost)} of {len(groups)} ({dict(by_path)})")
        for item in lost:
            print(f"    {item}")


if __name__ == "__main__":
    main()
