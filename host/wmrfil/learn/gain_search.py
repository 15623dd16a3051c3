"""Training targets by automated gain search (in place of the paper's trial and error).

For each situation, the constant (kx, ky) within the gain range that minimise the short-horizon
cost of `torch_plant.rollout`: a coarse log-spaced grid picks the start, then scipy's L-BFGS-B
refines log(k) with the exact gradient from torch autograd. The situations are independent, so
one L-BFGS-B run over all of them (the sum of their costs, 2 variables each) finds every optimum
at once.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
import torch
from scipy.optimize import minimize

from .gain_model import GainRange
from .torch_plant import LoopConstants, Situations, rollout

Progress = Callable[[str, int, int], None]


@dataclass(frozen=True)
class SearchResult:
    gains: np.ndarray  # (B, 2) optimal (kx, ky)
    cost: np.ndarray  # (B,) cost at the optimum
    grid_cost: np.ndarray  # (B,) best grid cost (the start)
    iterations: int


def _constant(gains: torch.Tensor) -> Callable[[torch.Tensor, torch.Tensor], torch.Tensor]:
    return lambda ref_pose, pose: gains


def search_gains(sit: Situations, gain_range: GainRange, loop: LoopConstants, grid_points: int = 5,
                 max_iter: int = 30, progress: Progress | None = None) -> SearchResult:
    n = len(sit)
    low, high = np.log(np.asarray(gain_range.low)), np.log(np.asarray(gain_range.high))
    grid = np.exp(np.linspace(low, high, grid_points))  # (G, 2)
    best_cost = np.full(n, np.inf)
    best = np.zeros((n, 2))
    total = grid_points * grid_points + max_iter
    done = 0
    with torch.no_grad():
        for kx in grid[:, 0]:
            for ky in grid[:, 1]:
                c = rollout(sit, _constant(torch.tensor([[kx, ky]], dtype=torch.float64).expand(n, 2)), loop).numpy()
                better = c < best_cost
                best_cost[better], best[better] = c[better], (kx, ky)
                done += 1
                if progress:
                    progress("grid", done, total)

    def objective(flat: np.ndarray) -> tuple[float, np.ndarray]:
        log_k = torch.tensor(flat.reshape(n, 2), dtype=torch.float64, requires_grad=True)
        cost = rollout(sit, _constant(torch.exp(log_k)), loop).sum()
        cost.backward()
        grad = log_k.grad
        if grad is None:  # backward() always fills it for a leaf that requires grad
            raise RuntimeError("gain search: no gradient after backward()")
        return float(cost.detach()), grad.numpy().ravel().copy()

    iterations = 0

    def callback(_: np.ndarray) -> None:
        nonlocal iterations
        iterations += 1
        if progress:
            progress("refine", done + iterations, total)

    bounds = [(float(lo), float(hi)) for _ in range(n) for lo, hi in zip(low, high)]
    res = minimize(objective, np.log(best).ravel(), jac=True, method="L-BFGS-B", bounds=bounds,
                   options={"maxiter": max_iter}, callback=callback)
    gains = np.exp(res.x.reshape(n, 2))
    with torch.no_grad():
        final = rollout(sit, _constant(torch.as_tensor(gains)), loop).numpy()
    keep = final <= best_cost  # L-BFGS-B descends the sum; never return worse than the grid point
    gains = np.where(keep[:, None], gains, best)
    return SearchResult(gains, np.minimum(final, best_cost), best_cost, iterations)
