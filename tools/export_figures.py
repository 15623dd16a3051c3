#!/usr/bin/env python3
"""Print docs/export.md's figures from fresh measurements (nothing typed in): the C inference's
gain error for 8/16 bits x per-channel/per-tensor on the committed model and on an untrained
(torch-initialised) one, and the closed-loop IAE of the proposed controller with the float network
vs the 8-bit and 16-bit quantised ones (the numpy twin of the quantised C model) on the paper's paths.

    PYTHONPATH=host .venv/bin/python tools/export_figures.py      (about 30 s)
"""
from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "host"))

import torch  # noqa: E402

from wmrfil.controllers.proposed import ProposedController  # noqa: E402
from wmrfil.disturbances import parse_disturbance  # noqa: E402
from wmrfil.experiments import Scenario, evaluate  # noqa: E402
from wmrfil.learn import export as ex  # noqa: E402
from wmrfil.resources import model_path
from wmrfil.learn.gain_model import GainMLP, GainRange  # noqa: E402
from wmrfil.learn.onnx_io import read_onnx  # noqa: E402
from wmrfil.sim import SimConfig, simulate  # noqa: E402
from wmrfil.trajectories import PAPER_PATHS, trajectory_by_name  # noqa: E402


def error_table() -> None:
    committed = read_onnx(model_path())
    torch.manual_seed(0)
    fresh = GainMLP(committed.input_mean, committed.input_std,
                    GainRange(tuple(map(float, committed.gain_min)), tuple(map(float, committed.gain_max)))).weights()
    print("| model | bits | scales | max error [1/s] | max [% of range] | mean [1/s] | mean [% of range] |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for label, w in (("committed", committed), ("untrained (torch init, seed 0)", fresh)):
        x = ex.error_test_set(w)
        for bits in (8, 16):
            for per_channel in (True, False):
                text = ex.gain_header(ex.quantise(w, bits, per_channel), label, "-")
                e = ex.measure_header(text, w, x)
                print(f"| {label} | {bits} | {'per channel' if per_channel else 'per tensor'} | {e.max_abs:.3g} | "
                      f"{100 * e.max_fraction:.3g} | {e.mean_abs:.3g} | {100 * e.mean_fraction:.3g} |")
        e = ex.measure_header(ex.gain_header(ex.quantise(w, 8), label, "-"), w, x, float_weights=True)
        print(f"| {label} | float build | - | {e.max_abs:.3g} | {100 * e.max_fraction:.3g} | {e.mean_abs:.3g} | "
              f"{100 * e.mean_fraction:.3g} |")


def closed_loop_table() -> None:
    w = read_onnx(model_path())
    models = {"float": w, "8-bit": ex.quantise(w, 8).dequantised(), "16-bit": ex.quantise(w, 16).dequantised()}
    print("\n| disturbance | network | " + " | ".join(PAPER_PATHS) + " |")
    print("| --- | --- |" + " --- |" * len(PAPER_PATHS))
    for dist in ("none", "paper"):
        sc = Scenario(disturbance=parse_disturbance(dist))
        nom = sc.nominal_robot()
        for name, model in models.items():
            cells = []
            for p in PAPER_PATHS:
                tr = trajectory_by_name(p)
                s = simulate(SimConfig(trajectory=tr, robot=sc.true_robot(), nominal=nom, disturbance=sc.disturbance),
                             ProposedController(nom.a, nom.limits, gain_model=model))
                cells.append(f"{evaluate(s, tr).iae:.5g}")
            print(f"| {dist} | {name} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    error_table()
    closed_loop_table()
