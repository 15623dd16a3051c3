"""The gain MLP as an ONNX file (built node by node, so the graph is exactly the documented formula).

Graph (opset 13), input "poses" float32 (n, 6), output "gains" float32 (n, 2):
    Sub(input_mean) -> Div(input_std) -> Gemm(w1, b1, transB) -> Sigmoid -> Gemm(w2, b2, transB)
    -> Sigmoid -> Gemm(w3, b3, transB) -> Sigmoid -> Mul(gain_span) -> Add(gain_min)
gain_span = gain_max - gain_min. The initializers carry these names; `read_onnx` needs them.
"""
from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..errors import InputError
from .weights import N_INPUTS, N_OUTPUTS, GainMlpWeights

if TYPE_CHECKING:
    import onnx

OPSET = 13
INPUT, OUTPUT = "poses", "gains"


class ModelFileError(InputError):
    """A gain model file that cannot be used; the message names the file and the problem."""


def build_onnx(w: GainMlpWeights, doc: str = "") -> "onnx.ModelProto":
    import onnx
    from onnx import TensorProto, helper, numpy_helper
    f32 = {name: np.asarray(getattr(w, name), dtype=np.float32) for name in GainMlpWeights.SHAPES}
    f32["gain_span"] = (f32["gain_max"] - f32["gain_min"]).astype(np.float32)
    inits = [numpy_helper.from_array(f32[n], n) for n in
             ("input_mean", "input_std", "w1", "b1", "w2", "b2", "w3", "b3", "gain_span", "gain_min")]
    nodes = [
        helper.make_node("Sub", [INPUT, "input_mean"], ["centred"]),
        helper.make_node("Div", ["centred", "input_std"], ["normalised"]),
        helper.make_node("Gemm", ["normalised", "w1", "b1"], ["z1"], transB=1),
        helper.make_node("Sigmoid", ["z1"], ["h1"]),
        helper.make_node("Gemm", ["h1", "w2", "b2"], ["z2"], transB=1),
        helper.make_node("Sigmoid", ["z2"], ["h2"]),
        helper.make_node("Gemm", ["h2", "w3", "b3"], ["z3"], transB=1),
        helper.make_node("Sigmoid", ["z3"], ["unit_gains"]),
        helper.make_node("Mul", ["unit_gains", "gain_span"], ["spanned"]),
        helper.make_node("Add", ["spanned", "gain_min"], [OUTPUT]),
    ]
    graph = helper.make_graph(nodes, "gain_mlp",
                              [helper.make_tensor_value_info(INPUT, TensorProto.FLOAT, ["n", N_INPUTS])],
                              [helper.make_tensor_value_info(OUTPUT, TensorProto.FLOAT, ["n", N_OUTPUTS])], inits)
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", OPSET)], producer_name="wmrfil",
                              doc_string=doc or "wmr-fil gain MLP: (x_ref, y_ref, psi_ref, x_h, y_h, psi) -> (kx, ky)")
    model.ir_version = 8  # readable by onnxruntime >= 1.10
    onnx.checker.check_model(model)
    return model


def write_onnx(w: GainMlpWeights, path: str | Path) -> None:
    import onnx
    onnx.save(build_onnx(w), str(path))


def read_onnx(path: str | Path) -> GainMlpWeights:
    """The weights of a gain model file; any problem raises ModelFileError naming the file."""
    import onnx
    from onnx import numpy_helper
    path = Path(path)
    if not path.is_file():
        raise ModelFileError(f"{path}: no such model file (train one with `host-tool train`)")
    try:
        model = onnx.load(str(path))
    except Exception as exc:  # onnx raises several types for a corrupt file
        raise ModelFileError(f"{path}: not a readable ONNX file ({type(exc).__name__})") from None
    arrays = {init.name: numpy_helper.to_array(init) for init in model.graph.initializer}
    missing = [n for n in GainMlpWeights.SHAPES if n not in arrays and n != "gain_max"]
    if "gain_span" not in arrays:
        missing.append("gain_span")
    if missing:
        raise ModelFileError(f"{path}: not a wmr-fil gain model (missing {', '.join(missing)})")
    values = {n: np.asarray(arrays[n], dtype=np.float32) for n in GainMlpWeights.SHAPES if n != "gain_max"}
    values["gain_max"] = (values["gain_min"] + np.asarray(arrays["gain_span"], dtype=np.float32)).astype(np.float32)
    try:
        return GainMlpWeights(**values)
    except ValueError as exc:
        raise ModelFileError(f"{path}: {exc}") from None


class OrtGainModel:
    """onnxruntime inference of a gain model file (one thread: the machine is shared)."""

    def __init__(self, path: str | Path) -> None:
        import onnxruntime as ort
        read_onnx(path)  # clear errors for a wrong file before onnxruntime's own
        options = ort.SessionOptions()
        options.intra_op_num_threads = 1
        options.inter_op_num_threads = 1
        self._session = ort.InferenceSession(str(path), options, providers=["CPUExecutionProvider"])

    def forward(self, x: np.ndarray) -> np.ndarray:
        out = self._session.run([OUTPUT], {INPUT: np.asarray(x, dtype=np.float32).reshape(-1, N_INPUTS)})[0]
        return np.asarray(out, dtype=np.float64)
