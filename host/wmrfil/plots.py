"""Figures in the style of the paper's figures 8-11: path vs reference, distance error, control history."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


@dataclass(frozen=True)
class Series:
    """One run: times, the path of h, the reference it tracked, the limited (u, w) commands."""

    label: str
    t: np.ndarray
    x_h: np.ndarray
    y_h: np.ndarray
    x_ref: np.ndarray
    y_ref: np.ndarray
    u_cmd: np.ndarray
    w_cmd: np.ndarray


def plot_series(runs: Sequence[Series], path: str | Path, title: str) -> None:
    fig, axes = plt.subplots(2, 2, figsize=(11, 8))
    ax_path, ax_err, ax_u, ax_w = axes.ravel()
    ref = runs[0]
    ax_path.plot(ref.x_ref, ref.y_ref, "k--", lw=1.2, label="reference")
    for run in runs:
        ax_path.plot(run.x_h, run.y_h, lw=1, label=run.label)
        ax_err.plot(run.t, np.hypot(run.x_ref - run.x_h, run.y_ref - run.y_h), lw=1, label=run.label)
        ax_u.plot(run.t, run.u_cmd, lw=1, label=run.label)
        ax_w.plot(run.t, run.w_cmd, lw=1, label=run.label)
    ax_path.set(xlabel="x [m]", ylabel="y [m]", title=title)
    ax_path.axis("equal")
    ax_err.set(xlabel="t [s]", ylabel="distance error [m]", title="distance error")
    ax_u.set(xlabel="t [s]", ylabel="u_cmd [m/s]", title="linear velocity command")
    ax_w.set(xlabel="t [s]", ylabel="w_cmd [rad/s]", title="angular velocity command")
    for ax in axes.ravel():
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_cases(cases: Sequence["CaseResult"], path: str | Path, title: str = "") -> None:  # type: ignore[name-defined] # noqa: F821
    """Simulated runs of several controllers on one path."""
    from .model import X_H, Y_H
    runs = []
    for case in cases:
        sim = case.sim
        n = len(sim.t) - 1
        runs.append(Series(case.controller, sim.t[:n], sim.states[:n, 0, X_H], sim.states[:n, 0, Y_H],
                           sim.reference.x_ref[:n], sim.reference.y_ref[:n], sim.commands[:, 0, 0],
                           sim.commands[:, 0, 1]))
    plot_series(runs, path, title or f"{cases[0].trajectory}: path")
