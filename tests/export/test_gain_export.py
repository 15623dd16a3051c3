"""host-tool export: the quantised C gain MLP against torch, the issue's error bounds, the CLI's
figures and errors, and the committed headers are what the generators write today."""

from __future__ import annotations

import importlib.util
import re
from pathlib import Path

import numpy as np
import onnx
import pytest
import torch

from wmrfil import cli
from wmrfil.learn import export as ex
from wmrfil.resources import generated_header, model_path
from wmrfil.learn.gain_model import GainMLP
from wmrfil.learn.onnx_io import read_onnx

REPO = Path(__file__).resolve().parents[2]
BOUND = {8: 0.005, 16: 0.001}  # of the gain range (issue 14; issue 5 allowed 2 % at 8 bits)
TORCH_VS_NUMPY = 1e-5  # float32 torch vs the float64 numpy forward the export compares with


def torch_gains(x: np.ndarray) -> np.ndarray:
    model = GainMLP.from_weights(read_onnx(model_path()))
    with torch.no_grad():
        return model(torch.tensor(x, dtype=torch.float32)).double().numpy()


@pytest.fixture(scope="module", params=[8, 16])
def exported(request: pytest.FixtureRequest, c_compiler: None,
             tmp_path_factory: pytest.TempPathFactory) -> tuple[ex.ExportResult, ex.CGainModel]:
    d = tmp_path_factory.mktemp(f"export{request.param}")
    result = ex.export(model_path(), request.param, d / "gain_mlp.h")
    lib = ex.compile_core_library(d / "libnn.so", header_dir=d)
    return result, ex.CGainModel(lib)


def test_c_mlp_agrees_with_torch_within_the_reported_error(exported) -> None:  # type: ignore[no-untyped-def]
    result, c_model = exported
    w = read_onnx(model_path())
    x = ex.error_test_set(w)  # the export's test set
    ref = torch_gains(x)
    assert np.abs(ref - w.forward(x)).max() < TORCH_VS_NUMPY
    err = np.abs(c_model.forward(x) - ref)
    assert err.max() <= result.error.max_abs + TORCH_VS_NUMPY
    assert err.mean() <= result.error.mean_abs + TORCH_VS_NUMPY
    assert result.error.max_abs > 1e-7  # the figure is a real quantisation error, not a float copy


def test_error_is_within_the_issue_bounds_on_other_inputs(exported) -> None:  # type: ignore[no-untyped-def]
    result, c_model = exported
    assert result.error.max_fraction < BOUND[result.bits]
    # another draw, and inputs far outside the training data
    w = read_onnx(model_path())
    rng = np.random.default_rng(7)
    far = np.column_stack([rng.uniform(-100, 100, (2000, 2)), rng.uniform(-np.pi, np.pi, 2000),
                           rng.uniform(-100, 100, (2000, 2)), rng.uniform(-np.pi, np.pi, 2000)])
    for x in (ex.error_test_set(w, 3000, seed=99), far.astype(np.float32).astype(np.float64)):
        err = np.abs(c_model.forward(x) - torch_gains(x))
        assert err.max() / result.error.gain_range < BOUND[result.bits]


def test_float_build_equals_torch(c_compiler: None, tmp_path: Path) -> None:
    lib = ex.compile_core_library(tmp_path / "libnn_f.so", float_weights=True)
    x = ex.error_test_set(read_onnx(model_path()), 3000)
    assert np.abs(ex.CGainModel(lib).forward(x) - torch_gains(x)).max() < 1e-5


def test_per_tensor_scales_are_one_per_tensor() -> None:
    w = read_onnx(model_path())
    per_tensor, per_channel = ex.quantise(w, 8, per_channel=False), ex.quantise(w, 8)
    for t, c in zip(per_tensor.layers, per_channel.layers):
        assert np.unique(t.scale).size == 1 and np.unique(c.scale).size > 1
        assert np.abs(c.q).max(axis=1).min() == 127  # every row uses the full range
        assert np.abs(t.q).max() == 127 and np.abs(t.q).max(axis=1).min() < 127


def test_cli_prints_the_measured_figures(c_compiler: None, tmp_path: Path,
                                         capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "g.h"
    assert cli.main(["export", "--bits", "16", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    m = re.search(r"max ([0-9.e+-]+) 1/s .* mean ([0-9.e+-]+) 1/s", text)
    assert m, text
    assert 0 < float(m.group(2)) <= float(m.group(1)) < BOUND[16] * 9.9
    assert "GAIN_MLP_WEIGHT_BITS 16" in out.read_text()


def _narrow_model(path: Path) -> Path:
    model = onnx.load(str(model_path()))
    for init in model.graph.initializer:
        if init.name in ("w1", "b1"):
            arr = onnx.numpy_helper.to_array(init)
            init.CopyFrom(onnx.numpy_helper.from_array(arr[:40].copy(), init.name))
    onnx.save(model, str(path))
    return path


@pytest.mark.parametrize("case, message", [
    ("missing", "no such model file"),
    ("garbage", "not a readable ONNX file"),
    ("narrow", "w1 has shape (40, 6), expected (50, 6)"),
    ("bits", "invalid choice: 4"),
    ("outdir", "no such directory"),
])
def test_cli_errors_are_one_line_and_exit_2(case: str, message: str, tmp_path: Path,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    model, out, extra = tmp_path / "m.onnx", tmp_path / "g.h", []
    if case == "garbage":
        model.write_bytes(b"\x08garbage")
    elif case == "narrow":
        _narrow_model(model)
    elif case == "bits":
        model, extra = model_path(), ["--bits", "4"]
    elif case == "outdir":
        model, out = model_path(), tmp_path / "nowhere" / "g.h"
    assert cli.main(["export", "--model", str(model), "--out", str(out), *extra]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err and "Traceback" not in err, err
    assert not out.exists()


def test_committed_gain_header_is_fresh() -> None:
    text, _ = ex.render_gain_header(model_path(), 8, per_channel=True)
    assert (REPO / "firmware" / "generated" / "gain_mlp.h").read_text() == text, \
        "firmware/generated/gain_mlp.h is stale: run `host-tool export`"


def test_committed_mrac_header_is_fresh() -> None:
    spec = importlib.util.spec_from_file_location("gen_mrac_header", REPO / "tools" / "gen_mrac_header.py")
    assert spec and spec.loader
    gen = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(gen)
    assert generated_header(ex.MRAC_HEADER).read_text() == gen.render(), \
        "firmware/generated/mrac_constants.h is stale: run tools/gen_mrac_header.py"


def test_firmware_gain_model_follows_the_header(tmp_path: Path) -> None:
    w8 = ex.firmware_gain_model()  # the committed header: 8-bit per channel
    np.testing.assert_array_equal(w8.layers[1].q, ex.quantise(read_onnx(model_path()), 8).layers[1].q)
    other = tmp_path / "g.h"
    other.write_text(ex.render_gain_header(model_path(), 16, per_channel=False)[0])
    np.testing.assert_array_equal(ex.firmware_gain_model(other).layers[0].q,
                                  ex.quantise(read_onnx(model_path()), 16, False).layers[0].q)
    stale = tmp_path / "m.onnx"
    _narrow_model(stale)
    with pytest.raises(ex.ExportError, match="exported from another model"):
        ex.firmware_gain_model(other, stale)


def test_twin_kernel_is_the_c_kernel_bit_for_bit(exported) -> None:  # type: ignore[no-untyped-def]
    """learn/gain_kernel.py computes the firmware's integers: the same gains to the last bit on the
    export's test set and far outside it (one activation step apart would be 1.5e-4 1/s)."""
    result, c_model = exported
    w = read_onnx(model_path())
    twin = ex.quantise(w, result.bits).kernel()
    rng = np.random.default_rng(3)
    far = np.column_stack([rng.uniform(-300, 300, (2000, 2)), rng.uniform(-np.pi, np.pi, 2000),
                           rng.uniform(-300, 300, (2000, 2)), rng.uniform(-np.pi, np.pi, 2000)])
    for x in (ex.error_test_set(w, 5000, seed=11), far.astype(np.float32).astype(np.float64)):
        np.testing.assert_array_equal(c_model.forward(x), twin.forward(x))
    # the kernel's integers are what the C accumulates: no row can overflow int32 for any input
    for layer in ex.quantise(w, result.bits).layers:
        assert (np.abs(layer.bias) + 32768 * np.abs(layer.q).sum(axis=1)).max() < 2 ** 31


def test_accumulator_bound_makes_16_bit_rows_coarser_only_where_needed() -> None:
    """At 16 bits the no-overflow scale binds for rows with a large sum |w| (layer 2's 50 inputs);
    at 8 bits every row keeps the full +-127."""
    w = read_onnx(model_path())
    q8, q16 = ex.quantise(w, 8), ex.quantise(w, 16)
    assert all(np.abs(layer.q).max(axis=1).min() == 127 for layer in q8.layers)
    peak16 = np.abs(q16.layers[1].q).max(axis=1)
    assert peak16.max() < 32767 and peak16.min() > 1000  # bound binds, still > 10 bits per weight
