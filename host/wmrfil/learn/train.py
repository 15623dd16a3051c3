"""Train the gain MLP, in one of two modes, and write the model files.

search:  targets by gain search (gain_search.py, in fixed chunks of situations on a Dask client:
         search_on_dask.py, so the targets do not depend on the cluster), then supervised backpropagation of the MSE
         between the network's unit gains and the targets' (the paper's procedure, automated).
rollout: the short-horizon tracking cost itself, backpropagated through the differentiable
         closed loop (torch_plant.py) into the network; no targets.
Both use Adam at the paper's learning rate 0.02 (table 1), minibatches, one torch thread, and
every random draw from the seed, so a seed reproduces the model bit for bit. The model kept is
the epoch with the lowest validation loss (the search targets are noisy: past it the network
fits the noise).

Files written to the output directory (docs/controller.md):
    gain_mlp.pt    torch state_dict + metadata     gain_mlp.onnx  the model (onnx_io.py)
    gain_mlp.json  metadata (normalisation, gain range, seed, losses, times)
    training_loss.png  figure 4: loss per epoch (train and validation)
"""
from __future__ import annotations

import json
import time
from dataclasses import asdict, dataclass, field
from enum import Enum
from pathlib import Path
from typing import Any, Callable

import numpy as np
import torch

from .gain_model import INPUT_NAMES, GainMLP, GainRange, network_inputs
from .search_on_dask import search_gains_chunked
from .onnx_io import write_onnx
from ..progress import ProgressDisplay
from ..robots import DEFAULT_ROBOT, load_robot
from .situations import SituationSpec, sample_situations
from .torch_plant import LoopConstants, Situations, rollout

FORMAT = "wmrfil-gain-mlp/1"
MODEL_FILES = ("gain_mlp.pt", "gain_mlp.onnx", "gain_mlp.json", "training_loss.png")


class TrainMode(str, Enum):
    SEARCH = "search"
    ROLLOUT = "rollout"


@dataclass(frozen=True)
class TrainConfig:
    mode: TrainMode = TrainMode.SEARCH
    epochs: int = 200
    samples: int = 1000
    seed: int = 0
    learning_rate: float = 0.02
    batch_size: int = 64
    validation_fraction: float = 0.2
    test_samples: int = 300
    search_grid: int = 5
    search_iterations: int = 30
    gain_range: GainRange = field(default_factory=lambda: GainRange((0.1, 0.1), (10.0, 10.0)))
    situations: SituationSpec = field(default_factory=SituationSpec)
    loop: LoopConstants = field(default_factory=lambda: LoopConstants.for_robot(load_robot(DEFAULT_ROBOT).params()))

    def __post_init__(self) -> None:
        object.__setattr__(self, "mode", TrainMode(self.mode))
        if self.epochs < 1 or self.samples < 5 or self.batch_size < 1 or self.test_samples < 1:
            raise ValueError("training needs epochs >= 1, samples >= 5, batch size >= 1, test samples >= 1")
        if not 0 < self.validation_fraction < 1 or not self.learning_rate > 0:
            raise ValueError("validation fraction must be in (0, 1) and the learning rate > 0")


def robot_config(robot_name: str = "table2", saturation: str = "paper", scale: float | None = None,
                 **overrides: object) -> TrainConfig:
    """The training of one robot's network (issues 11, 18): situations around that robot file's
    parameters, the loop with its a and limits, and eq. 41's saturation as the controller will use it
    ("paper": lx = 0.1 m/s; "limits": scale x min(u_max, a w_max), by default the scale of
    controllers/proposed.py's ProposedOptions)."""
    from ..control_law import SATURATION
    from ..controllers.proposed import ProposedOptions, Saturation, saturation_from_limits
    robot = load_robot(robot_name).params()
    scale = ProposedOptions().saturation_scale if scale is None else scale
    lx = SATURATION if Saturation(saturation) is Saturation.PAPER \
        else saturation_from_limits(robot.a, robot.limits, scale)
    return TrainConfig(situations=SituationSpec(robot=robot_name), loop=LoopConstants.for_robot(robot, lx),
                       **overrides)  # type: ignore[arg-type]


@dataclass
class TrainResult:
    model: GainMLP
    train_loss: list[float]
    validation_loss: list[float]
    metadata: dict[str, object]


def situation_inputs(sit: Situations) -> np.ndarray:
    """The network's six inputs at the start of each situation (n, 6)."""
    ref = sit.ref[:, 0].numpy()
    s = sit.state0.numpy()
    return network_inputs(ref[:, 0], ref[:, 1], ref[:, 4], s[:, 0], s[:, 1], s[:, 2])


def mlp_gain_fn(model: GainMLP) -> Callable[[torch.Tensor, torch.Tensor], torch.Tensor]:
    def gains(ref_pose: torch.Tensor, pose: torch.Tensor) -> torch.Tensor:
        wrap = lambda a: torch.pi - torch.remainder(torch.pi - a, 2 * torch.pi)  # noqa: E731
        x = torch.stack([ref_pose[:, 0], ref_pose[:, 1], wrap(ref_pose[:, 2]), pose[:, 0], pose[:, 1],
                         wrap(pose[:, 2])], dim=-1)
        return model(x.float()).double()
    return gains


def closed_loop_cost(sit: Situations, gain_fn: Callable[[torch.Tensor, torch.Tensor], torch.Tensor],
                     loop: LoopConstants) -> float:
    with torch.no_grad():
        return float(rollout(sit, gain_fn, loop).mean())


class _BestValidation:
    """Keeps the weights of the epoch with the lowest validation loss (early stopping without
    stopping: the loss curve is still drawn to the end, the model is the best epoch's)."""

    def __init__(self) -> None:
        self.loss, self.epoch = float("inf"), -1
        self._state: dict[str, torch.Tensor] = {}

    def offer(self, loss: float, epoch: int, model: GainMLP) -> None:
        if loss < self.loss:
            self.loss, self.epoch = loss, epoch
            self._state = {k: v.detach().clone() for k, v in model.state_dict().items()}

    def restore(self, model: GainMLP) -> None:
        if self._state:
            model.load_state_dict(self._state)


def _minibatches(n: int, size: int, gen: torch.Generator) -> list[torch.Tensor]:
    return list(torch.randperm(n, generator=gen).split(size))


def train(config: TrainConfig, progress: ProgressDisplay | None = None, client: Any = None) -> TrainResult:
    """Train; the gain search of search mode runs on `client` (a Dask client) when given."""
    progress = progress or ProgressDisplay(enabled=False)
    torch.set_num_threads(1)
    torch.manual_seed(config.seed)
    gen = torch.Generator().manual_seed(config.seed)
    rng = np.random.default_rng(config.seed)
    t_start = time.monotonic()
    sit = sample_situations(config.samples, rng, config.situations)
    test = sample_situations(config.test_samples, np.random.default_rng(config.seed + 10_000), config.situations)
    inputs = situation_inputs(sit)
    mean, std = inputs.mean(axis=0), np.maximum(inputs.std(axis=0), 1e-3)
    model = GainMLP(mean, std, config.gain_range)
    n_val = max(1, int(round(config.validation_fraction * config.samples)))
    order = torch.randperm(config.samples, generator=gen)
    val_idx, train_idx = order[:n_val], order[n_val:]
    optimiser = torch.optim.Adam(model.parameters(), lr=config.learning_rate)
    train_loss: list[float] = []
    val_loss: list[float] = []
    search_time = 0.0
    extra: dict[str, object] = {}
    best = _BestValidation()
    if config.mode is TrainMode.SEARCH:
        t0 = time.monotonic()
        found = search_gains_chunked(sit, config.gain_range, config.loop, config.search_grid,
                                     config.search_iterations, client,
                                     progress=lambda stage, d, t: progress(f"search {stage}", d, t))
        search_time = time.monotonic() - t0
        low, high = np.asarray(config.gain_range.low), np.asarray(config.gain_range.high)
        targets = torch.as_tensor((found.gains - low) / (high - low), dtype=torch.float32)
        x = torch.as_tensor(inputs, dtype=torch.float32)
        extra = {"search_time_s": search_time, "search_iterations": found.iterations,
                 "search_mean_cost": float(found.cost.mean()), "search_mean_grid_cost": float(found.grid_cost.mean()),
                 "target_gain_mean": found.gains.mean(axis=0).tolist(),
                 "target_gain_std": found.gains.std(axis=0).tolist()}
        for epoch in range(config.epochs):
            model.train()
            total = 0.0
            for batch in _minibatches(len(train_idx), config.batch_size, gen):
                idx = train_idx[batch]
                loss = torch.mean((model.unit_gains(x[idx]) - targets[idx]) ** 2)
                optimiser.zero_grad()
                loss.backward()
                optimiser.step()
                total += float(loss.detach()) * len(idx)
            train_loss.append(total / len(train_idx))
            with torch.no_grad():
                val_loss.append(float(torch.mean((model.unit_gains(x[val_idx]) - targets[val_idx]) ** 2)))
            best.offer(val_loss[-1], epoch, model)
            progress("train", epoch + 1, config.epochs, f"mse {train_loss[-1]:.4f} val {val_loss[-1]:.4f}")
    else:
        train_sit, val_sit = sit.subset(train_idx), sit.subset(val_idx)
        gain_fn = mlp_gain_fn(model)
        for epoch in range(config.epochs):
            total = 0.0
            for batch in _minibatches(len(train_sit), config.batch_size, gen):
                loss = rollout(train_sit.subset(batch), gain_fn, config.loop).mean()
                optimiser.zero_grad()
                loss.backward()
                optimiser.step()
                total += float(loss.detach()) * len(batch)
            train_loss.append(total / len(train_sit))
            val_loss.append(closed_loop_cost(val_sit, gain_fn, config.loop))
            best.offer(val_loss[-1], epoch, model)
            progress("train", epoch + 1, config.epochs, f"cost {train_loss[-1]:.4f} val {val_loss[-1]:.4f}")
    best.restore(model)
    training_time = time.monotonic() - t_start
    model.eval()
    baseline = torch.tensor([[0.1, 0.1]], dtype=torch.float64)
    robot = load_robot(config.situations.robot)
    metadata: dict[str, object] = {
        "format": FORMAT, "robot": {"name": robot.name, "source": robot.source, "alpha": list(robot.alpha())}, "inputs": list(INPUT_NAMES), "outputs": ["kx", "ky"],
        "input_mean": [float(v) for v in mean], "input_std": [float(v) for v in std],
        "gain_min": list(config.gain_range.low), "gain_max": list(config.gain_range.high),
        "mode": config.mode.value, "seed": config.seed, "epochs": config.epochs, "samples": config.samples,
        "learning_rate": config.learning_rate, "batch_size": config.batch_size,
        "loss": "mse of unit gains" if config.mode is TrainMode.SEARCH else "rollout tracking cost",
        "final_train_loss": train_loss[-1], "final_validation_loss": val_loss[-1],
        "kept_epoch": best.epoch + 1, "kept_validation_loss": best.loss,
        "training_time_s": training_time, "torch_version": torch.__version__,
        "test_cost": {"model": closed_loop_cost(test, mlp_gain_fn(model), config.loop),
                      "kinematic_baseline_k0.1": closed_loop_cost(test, lambda r, p: baseline.expand(len(r), 2),
                                                                  config.loop)},
        "situations": asdict(config.situations), "loop": asdict(config.loop), **extra,
    }
    return TrainResult(model, train_loss, val_loss, metadata)


def save(result: TrainResult, out: str | Path) -> list[Path]:
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = [out / name for name in MODEL_FILES]
    torch.save({"state_dict": result.model.state_dict(), "metadata": result.metadata,
                "train_loss": result.train_loss, "validation_loss": result.validation_loss}, paths[0])
    write_onnx(result.model.weights(), paths[1])
    paths[2].write_text(json.dumps({**result.metadata, "train_loss": result.train_loss,
                                    "validation_loss": result.validation_loss}, indent=1) + "\n")
    plot_loss(result, paths[3])
    return paths


def plot_loss(result: TrainResult, path: str | Path) -> None:
    """Figure 4: training and validation loss per epoch."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6, 4))
    epochs = np.arange(1, len(result.train_loss) + 1)
    ax.semilogy(epochs, result.train_loss, label="train")
    ax.semilogy(epochs, result.validation_loss, label="validation")
    ax.set_xlabel("epoch")
    ax.set_ylabel(str(result.metadata["loss"]))
    kept = int(result.metadata["kept_epoch"])  # type: ignore[call-overload]
    ax.axvline(kept, color="grey", linestyle=":", label=f"kept: epoch {kept} (best validation)")
    ax.set_title(f"gain MLP training ({result.metadata['mode']} mode, seed {result.metadata['seed']})")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
