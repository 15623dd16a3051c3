"""`host-tool sweep --plot`: the IAE distribution of each controller, one panel per condition."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .stats import condition_of


def plot_distributions(rows: list[dict[str, str]], controllers: tuple[str, ...], path: str | Path,
                       title: str) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    several_noise = len({r["noise_sigma"] for r in rows}) > 1
    several_robots = len({r["robot"] for r in rows}) > 1
    conditions = sorted({(r["engine"], condition_of(r, several_noise, several_robots)) for r in rows})
    cols = min(4, len(conditions))
    nrows = (len(conditions) + cols - 1) // cols
    fig, axes = plt.subplots(nrows, cols, figsize=(4 * cols, 3.2 * nrows), squeeze=False)
    for ax, (engine, cond) in zip(axes.flat, conditions):
        data, labels = [], []
        for c in controllers:
            v = [float(r["iae"]) for r in rows if r["engine"] == engine and r["controller"] == c
                 and condition_of(r, several_noise, several_robots) == cond]
            if v:
                data.append(np.array(v))
                labels.append(c)
        ax.boxplot(data, showfliers=True, whis=(5, 95))
        ax.set_xticks(range(1, len(labels) + 1), labels, rotation=20)
        ax.set_yscale("log")
        ax.set_title(f"{cond} ({engine})", fontsize=9)
        ax.set_ylabel("IAE [m s]")
    for ax in list(axes.flat)[len(conditions):]:
        ax.set_visible(False)
    fig.suptitle(f"{title}: IAE per run (box: quartiles, whiskers: 5-95 %)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
