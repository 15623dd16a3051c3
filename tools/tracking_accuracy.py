#!/usr/bin/env python3
"""README "Tracking accuracy": last-10-s RMS distance error of a 30 s circle, no disturbance, on
the default robot: the proposed controller (committed gain model) and the fixed-gain kinematic
law, on the ideal kinematic plant, on eq. 12, and on the emulated robot (`sim --plant emulated`,
which predicts `track` to 0.2 % IAE) against the firmware's wheel-loop rate and gain.

    .venv/bin/python tools/tracking_accuracy.py
"""
from __future__ import annotations

import tempfile
from importlib import resources
from pathlib import Path

import numpy as np

from wmrfil.experiments import Scenario, run_case
from wmrfil.model import PlantKind
from wmrfil.trajectories import trajectory_by_name

WINDOW_S = 10.0


def rms_last(case) -> float:  # type: ignore[no-untyped-def]
    err = case.sim.distance_error()[:-1, 0]
    t = case.sim.t[:-1]
    return float(np.sqrt(np.mean(err[t > t[-1] - WINDOW_S + 1e-9] ** 2)))


def variant(tmp: Path, rate: int, kp: float) -> str:
    text = resources.files("wmrfil.robots").joinpath("table2.toml").read_text()
    lines = [(f"kp = {kp}" if ln.startswith("kp = ") else f"rate_hz = {rate}" if ln.startswith("rate_hz = ") else ln)
             for ln in text.splitlines()]
    path = tmp / f"table2-{rate}hz-kp{kp}.toml"
    path.write_text("\n".join(lines) + "\n")
    return str(path)


def main() -> None:
    circle = trajectory_by_name("circle")
    rows = [("ideal kinematic plant", Scenario(plant=PlantKind.KINEMATIC)),
            ("eq. 12 (alpha of the robot file)", Scenario(plant=PlantKind.DYNAMIC))]
    with tempfile.TemporaryDirectory() as tmp:
        for rate in (10, 100):
            for kp in (0.0, 0.01, 0.02, 0.03, 0.05):
                rows.append((f"emulated, wheel loop {rate} Hz, kp {kp:g}",
                             Scenario(plant=PlantKind.EMULATED, robot_name=variant(Path(tmp), rate, kp))))
        print("| plant | proposed [mm] | kinematic law [mm] |\n| --- | --- | --- |")
        for label, scenario in rows:
            # proposed-paper: the configuration the firmware's PROPOSED runs
            cells = [f"{rms_last(run_case(c, circle, scenario)) * 1e3:.1f}" for c in ("proposed-paper", "kinematic")]
            print(f"| {label} | " + " | ".join(cells) + " |", flush=True)


if __name__ == "__main__":
    main()
