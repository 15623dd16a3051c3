"""Read the gain MLP from any ONNX graph of the documented layout, whatever its tensor names.

`onnx_io.read_onnx` needs wmrfil's initializer names; a 6-50-50-2 model exported by another tool
(torch.onnx.export of the same network names its weights "hidden1.weight", folds gain_span into an
anonymous constant, may write constants as Constant nodes or a layer as MatMul + Add) has the same
computation. This reader follows the graph from its input instead and accepts, in order:

    Sub(mean)  then  Div(std) or Mul(1 / std)
    three times:  Gemm(W, b) [transB 0 or 1, alpha = beta = 1]  or  MatMul(W) then Add(b);  Sigmoid
    Mul(gain_span)  then  Add(gain_min)                   (constant operands on either side)

Anything else, or a wrong shape, raises ModelFileError naming the file and the node.
"""
from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .onnx_io import ModelFileError
from .weights import GainMlpWeights

if TYPE_CHECKING:
    import onnx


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


def read_gain_mlp(path: str | Path) -> GainMlpWeights:
    """The weights of a 6-50-50-2 gain MLP file in the layout above (any tensor names)."""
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

