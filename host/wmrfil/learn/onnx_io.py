"""The gain MLP as an ONNX file (built node by node, so the graph is exactly the documented formula).

Graph (opset 13), input "poses" float32 (n, 6), output "gains" float32 (n, 2):
    Sub(input_mean) -> Div(input_std) -> Gemm(w1, b1, transB) -> Sigmoid -> Gemm(w2, b2, transB)
    -> Sigmoid -> Gemm(w3, b3, transB) -> Sigmoid -> Mul(gain_span) -> Add(gain_min)
gain_span = gain_max - gain_min.

`read_onnx` is the one reader (sim, train, export and the firmware twin use it). It does not rely
on wmrfil's tensor names: a 6-50-50-2 model exported by another tool (torch.onnx.export names its
weights "hidden1.weight", folds gain_span into an anonymous constant, may write constants as
Constant nodes or a layer as MatMul + Add) has the same computation. It follows the graph from its
input and accepts, in order:

    Sub(mean)  then  Div(std) or Mul(1 / std)
    three times:  Gemm(W, b) [transB 0 or 1, alpha = beta = 1]  or  MatMul(W) then Add(b);  Sigmoid
    Mul(gain_span)  then  Add(gain_min)                   (constant operands on either side)

Anything else, or a wrong shape, raises ModelFileError naming the file and the node.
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


class _Walker:
    def __init__(self, path: Path, graph: "onnx.GraphProto") -> None:
        from onnx import numpy_helper
        self.path = path
        self.consts: dict[str, np.ndarray] = {i.name: numpy_helper.to_array(i) for i in graph.initializer}
        self.nodes = []
        for node in graph.node:
            if node.op_type == "Constant" and node.attribute and node.attribute[0].name == "value":
                self.consts[node.output[0]] = numpy_helper.to_array(node.attribute[0].t)
            else:
                self.nodes.append(node)
        inputs = [i.name for i in graph.input if i.name not in self.consts]
        if len(inputs) != 1 or len(graph.output) != 1:
            self.fail(f"expected one input and one output, found {len(inputs)} and {len(graph.output)}")
        self.tensor = inputs[0]
        self.output = graph.output[0].name
        self.used = 0

    def fail(self, why: str) -> None:
        raise ModelFileError(f"{self.path}: not a gain MLP of the documented layout ({why})")

    def next(self, *ops: str) -> "onnx.NodeProto":
        """The one node that consumes the current tensor; it must be one of ops."""
        users = [n for n in self.nodes if self.tensor in n.input]
        if len(users) != 1:
            self.fail(f"{self.tensor!r} feeds {len(users)} nodes, expected 1")
        node = users[0]
        if node.op_type not in ops:
            self.fail(f"expected {' or '.join(ops)} after {self.tensor!r}, found {node.op_type}")
        self.tensor = node.output[0]
        self.used += 1
        return node

    def constant_operand(self, node: "onnx.NodeProto", previous: str, ordered: bool) -> np.ndarray:
        """The constant operand of a binary node; ordered: the data must be the first operand."""
        if len(node.input) != 2:
            self.fail(f"{node.op_type} with {len(node.input)} inputs")
        a, b = node.input
        if a == previous and b in self.consts:
            return np.asarray(self.consts[b], dtype=np.float64)
        if not ordered and b == previous and a in self.consts:
            return np.asarray(self.consts[a], dtype=np.float64)
        self.fail(f"{node.op_type} without a constant operand in the expected place")
        raise AssertionError  # unreachable

    def binary(self, *ops: str, ordered: bool = False) -> tuple[str, np.ndarray]:
        previous = self.tensor
        node = self.next(*ops)
        return node.op_type, self.constant_operand(node, previous, ordered)

    def linear(self) -> tuple[np.ndarray, np.ndarray]:
        """W (out, in) and b of a Gemm or MatMul + Add."""
        previous = self.tensor
        node = self.next("Gemm", "MatMul")
        if node.op_type == "MatMul":
            weight = self.constant_operand(node, previous, ordered=True).T
            _, bias = self.binary("Add")
            return weight, bias
        attrs = {a.name: (a.f if a.type == a.FLOAT else a.i) for a in node.attribute}
        if attrs.get("transA", 0) != 0 or attrs.get("alpha", 1.0) != 1.0 or attrs.get("beta", 1.0) != 1.0:
            self.fail("Gemm with transA, alpha or beta")
        if node.input[0] != previous or len(node.input) != 3 or node.input[1] not in self.consts \
                or node.input[2] not in self.consts:
            self.fail("Gemm without constant weights and bias")
        weight = np.asarray(self.consts[node.input[1]], dtype=np.float64)
        return (weight if attrs.get("transB", 0) else weight.T), np.asarray(self.consts[node.input[2]], np.float64)


def read_onnx(path: str | Path) -> GainMlpWeights:
    """The weights of a 6-50-50-2 gain MLP file in the layout above, whatever its tensor names;
    any problem raises ModelFileError naming the file (and the node)."""
    import onnx
    path = Path(path)
    if not path.is_file():
        raise ModelFileError(f"{path}: no such model file (train one with `host-tool train`)")
    try:
        model = onnx.load(str(path))
    except Exception as exc:  # onnx raises several types for a corrupt file
        raise ModelFileError(f"{path}: not a readable ONNX file ({type(exc).__name__})") from None
    walk = _Walker(path, model.graph)
    _, mean = walk.binary("Sub", ordered=True)
    previous = walk.tensor
    node = walk.next("Div", "Mul")
    scale = walk.constant_operand(node, previous, ordered=node.op_type == "Div")  # x / std, not std / x
    with np.errstate(divide="ignore"):
        std = scale if node.op_type == "Div" else 1.0 / scale
    layers = []
    for _ in range(3):
        layers.append(walk.linear())
        walk.next("Sigmoid")
    _, span = walk.binary("Mul")
    _, gain_min = walk.binary("Add")
    if walk.tensor != walk.output or walk.used != len(walk.nodes):
        walk.fail(f"{len(walk.nodes) - walk.used} nodes left over after the gain map")
    f32 = lambda a: np.asarray(a, dtype=np.float32).reshape(np.shape(a))  # noqa: E731
    try:
        return GainMlpWeights(f32(mean.ravel()), f32(np.broadcast_to(std, mean.ravel().shape)),
                              *(f32(v) for layer in layers for v in layer), f32(gain_min.ravel()),
                              f32(gain_min.ravel() + span.ravel()))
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
