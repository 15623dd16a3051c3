"""Training: a tiny model in seconds, reproducible for a seed, both modes, files and CLI."""
from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import torch

from wmrfil import cli
from wmrfil.controllers.kinematic import KinematicController, KinematicGains
from wmrfil.disturbances import Disturbance
from wmrfil.learn.onnx_io import read_onnx
from wmrfil.learn.situations import SituationSpec, sample_situations
from wmrfil.learn.torch_plant import LoopConstants, Situations, rollout
from wmrfil.learn.train import TrainConfig, train
from wmrfil.model import RobotParams, robot_by_name
from wmrfil.sim import SimConfig, simulate
from wmrfil.trajectories import Lemniscate

TINY = dict(epochs=3, samples=24, test_samples=8, search_grid=2, search_iterations=2,
            situations=SituationSpec(horizon_s=0.5))


@pytest.mark.parametrize("mode", ["search", "rollout"])
def test_tiny_training_is_reproducible_for_a_seed(mode: str) -> None:
    a = train(TrainConfig(mode=mode, seed=5, **TINY))  # type: ignore[arg-type]
    b = train(TrainConfig(mode=mode, seed=5, **TINY))  # type: ignore[arg-type]
    c = train(TrainConfig(mode=mode, seed=6, **TINY))  # type: ignore[arg-type]
    for pa, pb in zip(a.model.state_dict().values(), b.model.state_dict().values()):
        assert torch.equal(pa, pb)
    assert a.train_loss == b.train_loss
    assert not torch.equal(a.model.hidden1.weight, c.model.hidden1.weight)
    assert len(a.train_loss) == 3 and all(np.isfinite(a.train_loss))


def test_search_mode_learns_its_targets() -> None:
    """More epochs lower the training loss (the optimiser does descend)."""
    short = train(TrainConfig(mode="search", seed=1, **{**TINY, "epochs": 1}))  # type: ignore[arg-type]
    longer = train(TrainConfig(mode="search", seed=1, **{**TINY, "epochs": 40}))  # type: ignore[arg-type]
    assert longer.train_loss[-1] < 0.7 * short.train_loss[0]


def test_cli_train_writes_every_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "model"
    status = cli.main(["train", "--out", str(out), "--epochs", "2", "--samples", "10", "--mode", "rollout",
                       "--seed", "3"])
    captured = capsys.readouterr()
    assert status == 0, captured.err
    assert "train [" in captured.err  # the progress bar
    for name in ("gain_mlp.pt", "gain_mlp.onnx", "gain_mlp.json", "training_loss.png"):
        assert (out / name).stat().st_size > 0
    assert (out / "training_loss.png").read_bytes()[:4] == b"\x89PNG"
    meta = json.loads((out / "gain_mlp.json").read_text())
    assert meta["mode"] == "rollout" and meta["seed"] == 3 and len(meta["train_loss"]) == 2
    w = read_onnx(out / "gain_mlp.onnx")
    np.testing.assert_allclose(w.input_mean, meta["input_mean"], rtol=1e-6)
    np.testing.assert_allclose(w.gain_min, meta["gain_min"])
    np.testing.assert_allclose(w.gain_max, meta["gain_max"])
    state = torch.load(out / "gain_mlp.pt", weights_only=False)
    torch.testing.assert_close(state["state_dict"]["hidden2.weight"], torch.tensor(np.array(w.w2)))


@pytest.mark.parametrize("argv", [["train", "--epochs", "0"], ["train", "--mode", "magic"],
                                  ["train", "--samples", "x"]])
def test_cli_train_bad_arguments(argv: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.main(argv) == 2
    assert capsys.readouterr().err.count("\n") == 1


def test_torch_rollout_matches_the_numpy_simulator() -> None:
    """Same robot, gains, disturbance and start: the torch twin reproduces wmrfil.sim to 1e-9."""
    robot = robot_by_name("table2", 0.3)
    gains = KinematicGains(kx=0.8, ky=1.3)
    dist = Disturbance(kinematic_amp=0.7, dynamic_amp=0.4)
    path = Lemniscate()
    sim = simulate(SimConfig(trajectory=path, robot=robot, disturbance=dist, duration=3.0,
                             initial_state=(0.1, -0.2, 0.3, 0.2, 0.0)), KinematicController(robot.a, gains))
    ref = path.sample(sim.t)
    as_t = lambda a: torch.as_tensor(np.asarray(a, dtype=float))  # noqa: E731
    sit = Situations(as_t(np.stack([ref.x_ref, ref.y_ref, ref.x_ref_dot, ref.y_ref_dot, ref.psi_ref], -1)[None]),
                     as_t([[0.1, -0.2, 0.3, 0.2, 0.0]]), as_t([robot.alpha]), as_t([0.0]), as_t([0.7]), as_t([0.4]))
    cost = rollout(sit, lambda r, p: torch.tensor([[0.8, 1.3]], dtype=torch.float64),
                   replace(LoopConstants.for_robot(robot), smoothness_weight=0.0))
    err = sim.distance_error()[1:, 0]
    assert float(cost[0]) == pytest.approx(0.1 * float((err ** 2).sum()), rel=1e-9)


def test_situations_are_reproducible_and_varied() -> None:
    a = sample_situations(50, np.random.default_rng(2))
    b = sample_situations(50, np.random.default_rng(2))
    assert torch.equal(a.ref, b.ref) and torch.equal(a.alpha, b.alpha)
    assert (a.kin_amp > 0).any() and (a.kin_amp == 0).any()
    assert isinstance(robot_by_name("table2"), RobotParams)


def test_gain_search_on_a_two_worker_dask_cluster_gives_the_same_model() -> None:
    """`host-tool train --scheduler`: the search's chunks on Dask give what they give in process."""
    from wmrfil.cluster import dask_client, worker_count
    from wmrfil.learn.search_on_dask import SEARCH_CHUNK
    config = TrainConfig(mode="search", seed=2, **{**TINY, "samples": SEARCH_CHUNK + 7})  # type: ignore[arg-type]
    local = train(config)
    with dask_client(workers=2) as client:
        assert worker_count(client) == 2
        on_dask = train(config, client=client)
    for pa, pb in zip(local.model.state_dict().values(), on_dask.model.state_dict().values()):
        assert torch.equal(pa, pb)
    assert local.metadata["search_mean_cost"] == on_dask.metadata["search_mean_cost"]
    assert local.train_loss == on_dask.train_loss
