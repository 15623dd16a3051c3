"""The export reads any 6-50-50-2 gain MLP of the documented layout, whatever tool wrote it."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import onnx
import pytest
import torch
from onnx import TensorProto, helper, numpy_helper

from wmrfil.learn import export as ex
from wmrfil.resources import model_path
from wmrfil.learn.gain_model import GainMLP
from wmrfil.learn.onnx_io import ModelFileError, read_onnx


def assert_same_weights(a, b) -> None:  # type: ignore[no-untyped-def]
    for name in a.SHAPES:
        np.testing.assert_allclose(getattr(a, name), getattr(b, name), rtol=1e-6, atol=1e-7, err_msg=name)


def test_torch_onnx_export_of_the_network_reads_the_same(tmp_path: Path) -> None:
    w = read_onnx(model_path())
    path = tmp_path / "torch.onnx"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        torch.onnx.export(GainMLP.from_weights(w).eval(), (torch.zeros(1, 6),), str(path), input_names=["x"],
                          output_names=["k"], dynamic_axes={"x": {0: "n"}}, dynamo=False)
    names = {i.name for i in onnx.load(str(path)).graph.initializer}
    assert "hidden1.weight" in names and "w1" not in names  # not wmrfil's names
    assert_same_weights(read_onnx(path), w)
    a, _ = ex.render_gain_header(path, 8)
    b, _ = ex.render_gain_header(model_path(), 8)
    assert a.split("\n", 3)[3] == b.split("\n", 3)[3]  # all but the source line


def _matmul_model(w, path: Path, op_after_norm: str = "Mul", hidden_op: str = "Sigmoid") -> Path:  # type: ignore[no-untyped-def]
    """Constant nodes instead of initializers, MatMul + Add layers, Mul by 1 / std, anonymous names."""
    consts, nodes = {}, []

    def const(value: np.ndarray) -> str:
        name = f"c{len(consts)}"
        consts[name] = value
        nodes.append(helper.make_node("Constant", [], [name], value=numpy_helper.from_array(
            np.asarray(value, dtype=np.float32), name)))
        return name
    t = "in"
    def add(op: str, *others: str, first: bool = True) -> None:  # noqa: E306
        nonlocal t
        out = f"t{len(nodes)}"
        nodes.append(helper.make_node(op, [t, *others] if first else [*others, t], [out]))
        t = out
    add("Sub", const(w.input_mean))
    add(op_after_norm, const(1.0 / w.input_std) if op_after_norm == "Mul" else const(w.input_std),
        first=op_after_norm != "Mul")
    for wn, bn in (("w1", "b1"), ("w2", "b2"), ("w3", "b3")):
        add("MatMul", const(getattr(w, wn).T.copy()))
        add("Add", const(getattr(w, bn)), first=False)
        add(hidden_op)
    add("Mul", const(w.gain_max - w.gain_min), first=False)
    add("Add", const(w.gain_min))
    graph = helper.make_graph(nodes, "other_tool", [helper.make_tensor_value_info("in", TensorProto.FLOAT, ["n", 6])],
                              [helper.make_tensor_value_info(t, TensorProto.FLOAT, ["n", 2])])
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 13)])
    model.ir_version = 8
    onnx.save(model, str(path))
    return path


def test_matmul_add_constant_nodes_layout_reads_the_same(tmp_path: Path) -> None:
    w = read_onnx(model_path())
    path = _matmul_model(w, tmp_path / "matmul.onnx")
    x = ex.error_test_set(w, 500)
    import onnxruntime as ort
    sess = ort.InferenceSession(str(path), providers=["CPUExecutionProvider"])
    ort_gains = sess.run(None, {"in": x.astype(np.float32)})[0]
    np.testing.assert_allclose(ort_gains, w.forward(x), atol=1e-5)  # the file is the same model
    assert_same_weights(read_onnx(path), w)


@pytest.mark.parametrize("change, message", [
    ({"hidden_op": "Relu"}, "expected Sigmoid"),
    ({"op_after_norm": "Add"}, "expected Div or Mul"),
])
def test_other_layouts_are_refused_by_name(change: dict, message: str, tmp_path: Path) -> None:
    path = _matmul_model(read_onnx(model_path()), tmp_path / "other.onnx", **change)
    with pytest.raises(ModelFileError, match=f"other.onnx: not a gain MLP of the documented layout.*{message}"):
        read_onnx(path)
