#!/usr/bin/env python3
"""Issue 18's table, every controller: IAE on the paper's paths per robot and disturbance, seed 0
(what `host-tool compare --robot R --disturbance D --controller all --json` gives).

    .venv/bin/python tools/robot_tables.py [ROBOT,...]       (about 1 min per robot)
"""
from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "host"))
from wmrfil.controllers import CONTROLLER_NAMES  # noqa: E402
from wmrfil.disturbances import parse_disturbance  # noqa: E402
from wmrfil.experiments import Scenario, run_case  # noqa: E402
from wmrfil.robots import builtin_names  # noqa: E402
from wmrfil.trajectories import PAPER_PATHS, trajectory_by_name  # noqa: E402


def main() -> None:
    robots = sys.argv[1].split(",") if len(sys.argv) > 1 else builtin_names()
    names = " / ".join(CONTROLLER_NAMES)
    print(f"| robot | disturbance | " + " | ".join(f"{p} ({names})" for p in PAPER_PATHS) + " |")
    print("| --- " * (2 + len(PAPER_PATHS)) + "|")
    for robot in robots:
        for dist in ("none", "paper"):
            scenario = Scenario(disturbance=parse_disturbance(dist), robot_name=robot)
            cells = []
            for p in PAPER_PATHS:
                iae = [run_case(c, trajectory_by_name(p), scenario).metrics.iae for c in CONTROLLER_NAMES]
                cells.append(" / ".join(f"**{v:.2f}**" if v == min(iae) else f"{v:.2f}" for v in iae))
            print(f"| {robot} | {dist} | " + " | ".join(cells) + " |", flush=True)


if __name__ == "__main__":
    main()
