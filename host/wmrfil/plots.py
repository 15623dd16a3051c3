"""Figures in the style of the paper's figures 8-11: path vs reference, distance error, control history."""
from __future__ import annotations

from pathlib import Path
from typing import Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .experiments import CaseResult  # noqa: E402
from .model import X, Y  # noqa: E402


def plot_cases(cases: Sequence[CaseResult], path: str | Path, title: str = "") -> None:
    """One figure: the paths of several controllers on one reference, their errors and commands."""
    fig, axes = plt.subplots(2, 2, figsize=(11, 8))
    ax_path, ax_err, ax_u, ax_w = axes.ravel()
    ref = cases[0].sim.reference
    ax_path.plot(ref.x, ref.y, "k--", lw=1.2, label="reference")
    for case in cases:
        sim = case.sim
        ax_path.plot(sim.states[:, 0, X], sim.states[:, 0, Y], lw=1, label=case.controller)
        ax_err.plot(sim.t, sim.distance_error()[:, 0], lw=1, label=case.controller)
        ax_u.plot(sim.t[:-1], sim.commands[:, 0, 0], lw=1, label=case.controller)
        ax_w.plot(sim.t[:-1], sim.commands[:, 0, 1], lw=1, label=case.controller)
    v_ref, w_ref = ref.speed, ref.turn_rate
    ax_u.plot(ref.t, v_ref, "k--", lw=0.8, label="reference")
    ax_w.plot(ref.t, np.clip(w_ref, -10, 10), "k--", lw=0.8, label="reference")
    ax_path.set(xlabel="x [m]", ylabel="y [m]", title=title or f"{cases[0].trajectory}: path")
    ax_path.axis("equal")
    ax_err.set(xlabel="t [s]", ylabel="distance error [m]", title="distance error")
    ax_u.set(xlabel="t [s]", ylabel="u_ref [m/s]", title="linear velocity command")
    ax_w.set(xlabel="t [s]", ylabel="w_ref [rad/s]", title="angular velocity command")
    for ax in axes.ravel():
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
