"""The gain MLP: shape, activation, range, ONNX file and its inference, file errors."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import onnx
import pytest
import torch
from torch import nn

from wmrfil import cli
from wmrfil.controllers import proposed
from wmrfil.learn.gain_model import GainMLP, GainRange
from wmrfil.learn.onnx_io import ModelFileError, OrtGainModel, read_onnx, write_onnx
from wmrfil.learn.weights import GainMlpWeights

COMMITTED = Path(__file__).resolve().parents[2] / "models" / "gain_mlp.onnx"


def random_inputs(n: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    pos = rng.uniform(-20, 40, (n, 4))
    ang = rng.uniform(-np.pi, np.pi, (n, 2))
    return np.stack([pos[:, 0], pos[:, 1], ang[:, 0], pos[:, 2], pos[:, 3], ang[:, 1]], axis=-1)


def fresh_model(seed: int = 1) -> GainMLP:
    torch.manual_seed(seed)
    return GainMLP(np.arange(6.0), np.arange(1.0, 7.0), GainRange((0.1, 0.2), (10.0, 5.0)))


def test_network_is_6_50_50_2_with_sigmoid_hidden_units() -> None:
    model = fresh_model()
    linear = [m for m in model.modules() if isinstance(m, nn.Linear)]
    assert [(m.in_features, m.out_features) for m in linear] == [(6, 50), (50, 50), (50, 2)]
    graph = onnx.load(str(COMMITTED)).graph
    ops = [n.op_type for n in graph.node]
    assert ops == ["Sub", "Div", "Gemm", "Sigmoid", "Gemm", "Sigmoid", "Gemm", "Sigmoid", "Mul", "Add"]
    weights = read_onnx(COMMITTED)
    assert weights.w1.shape == (50, 6) and weights.w2.shape == (50, 50) and weights.w3.shape == (2, 50)
    # hidden units really are sigmoids: one unit's output is sigmoid(W1 x_n + b1) of the torch model
    x = torch.as_tensor(random_inputs(4), dtype=torch.float32)
    m = GainMLP.from_weights(weights)
    xn = (x - m.input_mean) / m.input_std
    by_hand = 1 / (1 + torch.exp(-(xn @ m.hidden1.weight.T + m.hidden1.bias)))
    torch.testing.assert_close(torch.sigmoid(m.hidden1(xn)), by_hand)


@pytest.mark.parametrize("source", ["committed", "fresh"])
def test_onnxruntime_equals_torch_within_1e5(source: str, tmp_path: Path) -> None:
    if source == "committed":
        path, model = COMMITTED, GainMLP.from_weights(read_onnx(COMMITTED))
    else:
        model, path = fresh_model(), tmp_path / "m.onnx"
        write_onnx(model.weights(), path)
    x = random_inputs(2000)
    with torch.no_grad():
        want = model(torch.as_tensor(x, dtype=torch.float32)).numpy()
    got = OrtGainModel(path).forward(x)
    assert np.abs(got - want).max() < 1e-5
    numpy_gains = read_onnx(path).forward(x)  # the controller's numpy forward pass
    assert np.abs(numpy_gains - want).max() < 1e-5


def test_gains_stay_in_the_range_even_far_outside_the_training_data() -> None:
    weights = fresh_model().weights()
    x = random_inputs(500) * 1000.0
    k = weights.forward(x)
    assert np.all(k >= weights.gain_min - 1e-9) and np.all(k <= weights.gain_max + 1e-9)
    assert np.all(np.isfinite(k))


def test_read_onnx_rejects_bad_files(tmp_path: Path) -> None:
    with pytest.raises(ModelFileError, match="no such model file"):
        read_onnx(tmp_path / "missing.onnx")
    junk = tmp_path / "junk.onnx"
    junk.write_bytes(b"\x00not an onnx model at all")
    with pytest.raises(ModelFileError, match="junk.onnx"):
        read_onnx(junk)
    w = read_onnx(COMMITTED)
    wrong = {name: getattr(w, name) for name in GainMlpWeights.SHAPES}
    wrong["w2"] = np.zeros((40, 50), dtype=np.float32)
    with pytest.raises(ValueError, match="w2 has shape"):
        GainMlpWeights(**wrong)
    # a wrong-shaped file: 6-40-50-2 written by hand
    model = onnx.load(str(COMMITTED))
    for init in model.graph.initializer:
        if init.name in ("w1", "b1"):
            arr = onnx.numpy_helper.to_array(init)
            init.CopyFrom(onnx.numpy_helper.from_array(arr[:40].copy(), init.name))
    bad = tmp_path / "narrow.onnx"
    onnx.save(model, str(bad))
    with pytest.raises(ModelFileError, match="narrow.onnx: gain model: w1 has shape"):
        read_onnx(bad)


@pytest.mark.parametrize("content", [None, b"garbage"])
def test_cli_missing_or_bad_model_gives_one_line_and_exit_2(content: bytes | None, tmp_path: Path,
                                                            monkeypatch: pytest.MonkeyPatch,
                                                            capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "gain_mlp.onnx"
    if content is not None:
        path.write_bytes(content)
    monkeypatch.setattr(proposed, "model_path", lambda: path)
    status = cli.main(["sim", "line", "--controller", "proposed", "--duration", "1"])
    err = capsys.readouterr().err
    assert status == 2
    assert err.count("\n") == 1 and str(path) in err and err.startswith("host-tool: error:")
