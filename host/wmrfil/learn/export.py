"""The gain MLP as a C header for the firmware: symmetric weight quantisation for the firmware's
integer kernel (learn/gain_kernel.py, core/nn_gains.c), header text, and the error of the C
inference (compiled and run, never imitated in Python).

Scheme (docs/export.md and docs/firmware.md give the measured reasons and the derivation):

* W: symmetric, q = round(W / s) in [-Q, Q], Q = 2^(bits-1) - 1 (127 or 32767), one scale s per
  output channel (row of W; `per_channel=False`: one per tensor, written out per row too), stored
  as int16 (the SMLAD kernel reads weight pairs). s is the larger of max|W_i| / Q and the scale
  that keeps the row's int32 accumulator from overflowing for any input (binding only at 16 bits).
* The activations are int16, a = (sigmoid - 0.5) 2^16; layer 1's inputs x_n are int32 at 2^-26.
  b becomes the accumulator's start B (int32), including layer 2's and 3's 0.5 offset.
* Each row's accumulator goes to the sigmoid table's input t = z 2^16 by an int32 multiplier and
  a per-layer shift. Only x_n = (x - mean) / std and the gain map are float, so the gains cannot
  leave [gain_min, gain_max]; `kernel()` is the firmware's arithmetic in numpy (the twin).
"""
from __future__ import annotations

import ctypes
import hashlib
import re
import shutil
import subprocess
import tempfile
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from ..errors import WmrError
from . import gain_kernel as gk
from ..resources import firmware_dir, generated_header, model_path
from .onnx_io import read_onnx
from .weights import N_HIDDEN, N_INPUTS, N_OUTPUTS, GainMlpWeights

GAIN_HEADER = "gain_mlp.h"  # under firmware/generated/ (resources.generated_header)
MRAC_HEADER = "mrac_constants.h"
OPTIONS_HEADER = "proposed_options.h"  # the build's controller: the paper's (committed) or the improved one
LAYERS = (("w1", "b1"), ("w2", "b2"), ("w3", "b3"))
SUPPORTED_BITS = (8, 16)
# z per accumulator step / weight scale: layer 1 sums floor(x_q q / 2^16), x_q at 2^-26 -> 2^-10;
# layers 2 and 3 sum q a, a at 2^-16
ACC_UNIT = (2.0 ** (16 - gk.INPUT_FRAC_BITS), 2.0 ** -16, 2.0 ** -16)
ACC_HEADROOM = 0.99  # the scale leaves 1 % of the int32 range unused


class ExportError(WmrError):
    """The export cannot go on (no C compiler, a bias out of range, ...); the message says why."""


@dataclass(frozen=True)
class QuantisedLayer:
    q: np.ndarray  # (out, in) int32 values in [-Q, Q]
    scale: np.ndarray  # (out,) float64 weight scale
    bias: np.ndarray  # (out,) int64: the accumulator's start B_i
    mult: np.ndarray  # (out,) int64: M_i, t = acc M_i / 2^shift
    shift: int
    acc_unit: float  # z per accumulator step, / scale

    def dequantised(self, offset: bool) -> tuple[np.ndarray, np.ndarray]:
        """(W, b) as float64 of the quantised weights (b back from B; `offset`: layers 2, 3's 0.5)."""
        s = self.scale
        b = self.bias.astype(np.float64)
        if offset:
            b = b - 32768.0 * self.q.sum(axis=1)
        return self.q * s[:, None], b * s * self.acc_unit


@dataclass(frozen=True)
class QuantisedGainMlp:
    source: GainMlpWeights
    bits: int
    per_channel: bool
    layers: tuple[QuantisedLayer, QuantisedLayer, QuantisedLayer]

    def dequantised(self) -> GainMlpWeights:
        """The quantised weights as a float model (the firmware's weights with float activations)."""
        wb = [layer.dequantised(n > 0) for n, layer in enumerate(self.layers)]
        s = self.source
        return GainMlpWeights(s.input_mean, s.input_std, *(np.asarray(a, dtype=np.float64) for pair in wb
                                                             for a in pair), s.gain_min, s.gain_max)

    def kernel(self) -> gk.FirmwareGainKernel:
        """The firmware's integer arithmetic on these weights (the Python twin's gain network)."""
        s = self.source
        layers = tuple(gk.KernelLayer(la.q.astype(np.int64), la.bias, la.mult, la.shift) for la in self.layers)
        f32 = lambda a: np.asarray(a, dtype=np.float32)  # noqa: E731
        return gk.FirmwareGainKernel(f32(s.input_mean), f32(s.input_std), layers,  # type: ignore[arg-type]
                                     f32(s.gain_min), f32(s.gain_max), gk.sigmoid_table())


def _layer(weight: np.ndarray, bias: np.ndarray, q_max: int, per_channel: bool, acc_unit: float,
           offset: bool, name: str) -> QuantisedLayer:
    peak = np.abs(weight).max(axis=1)
    # no overflow: |B| + 2^15 sum|q| < 2^31, B ~ |b| / (s u) + 2^15 sum q  =>  s >= that / 2^31
    need = (np.abs(bias) / acc_unit + 2.0 ** 16 * np.abs(weight).sum(axis=1)) / (ACC_HEADROOM * gk.ACC_LIMIT)
    scale = np.maximum(peak / q_max, need)
    if not per_channel:
        scale = np.full_like(scale, scale.max())
    scale = np.where(scale > 0, scale, 1.0)
    q = np.clip(np.rint(weight / scale[:, None]), -q_max, q_max).astype(np.int64)
    b = np.rint(bias / (scale * acc_unit)).astype(np.int64) + (32768 * q.sum(axis=1) if offset else 0)
    worst = np.abs(b) + 32768 * np.abs(q).sum(axis=1) + weight.shape[1]
    if np.any(worst >= gk.ACC_LIMIT):
        raise ExportError(f"{name}: the int32 accumulator could overflow; the model cannot be quantised this way")
    f = scale * acc_unit * 2.0 ** gk.T_FRAC_BITS  # t per accumulator step
    if np.any(f >= 1.0):
        raise ExportError(f"{name}: a weight scale is too large for the kernel's fixed point")
    shift = int(np.floor(np.log2((2 ** 31 - 1) / f.max())))
    mult = np.rint(f * 2.0 ** shift).astype(np.int64)
    while mult.max() >= 2 ** 31:  # rounding up at the top
        shift -= 1
        mult = np.rint(f * 2.0 ** shift).astype(np.int64)
    return QuantisedLayer(q, scale, b, mult, shift, acc_unit)


def quantise(w: GainMlpWeights, bits: int = 8, per_channel: bool = True) -> QuantisedGainMlp:
    """Symmetric quantisation of W (per output channel or per tensor) for the integer kernel."""
    if bits not in SUPPORTED_BITS:
        raise ExportError(f"weight bits must be one of {SUPPORTED_BITS}, got {bits}")
    q_max = 2 ** (bits - 1) - 1
    for fold in range(MAX_INPUT_FOLD + 1):
        folded = fold_input_scale(w, fold)
        try:
            layers = [_layer(np.asarray(getattr(folded, w_name), dtype=np.float64),
                             np.asarray(getattr(folded, b_name), dtype=np.float64),
                             q_max, per_channel, ACC_UNIT[n], n > 0, w_name)
                      for n, (w_name, b_name) in enumerate(LAYERS)]
        except ExportError as exc:
            if fold < MAX_INPUT_FOLD and str(exc).startswith(f"{LAYERS[0][0]}: a weight scale is too large"):
                continue
            raise
        if bits == 8:  # paired rows: layers 2 and 3 run through one assembly loop, one SSAT shift
            shift = min(layers[1].shift, layers[2].shift)
            layers[1:] = [_with_shift(la, shift) for la in layers[1:]]
        return QuantisedGainMlp(folded, bits, per_channel, (layers[0], layers[1], layers[2]))
    raise AssertionError("unreachable")


def _with_shift(layer: QuantisedLayer, shift: int) -> QuantisedLayer:
    """The layer requantised with a smaller shift: M_i = round(f_i 2^shift), each M a bit or so
    coarser (M keeps 30 bits or more: a relative error under 1e-9 of t)."""
    if shift == layer.shift:
        return layer
    f = layer.scale * layer.acc_unit * 2.0 ** gk.T_FRAC_BITS
    mult = np.rint(f * 2.0 ** shift).astype(np.int64)
    return QuantisedLayer(layer.q, layer.scale, layer.bias, mult, shift, layer.acc_unit)


MAX_INPUT_FOLD = 3  # layer 1's weights may be up to 2^3 times what the kernel's fixed point holds


def fold_input_scale(w: GainMlpWeights, fold: int) -> GainMlpWeights:
    """The same network with layer 1's weights divided by 2^fold and the normalised input multiplied
    by it (input_std / 2^fold): exact in binary floating point, so the function is unchanged. The
    kernel's layer-1 fixed point holds weights up to about 2 (the committed model: 1.9, fold 0); the
    per-robot networks at lx from the robot's limits (issue 18) reach 3-5. The price: the kernel's
    input clip (GAIN_MLP_INPUT_LIMIT normalised units) then acts at 1/2^fold of the distance."""
    if fold == 0:
        return w
    k = np.float32(2.0 ** fold)
    return replace(w, input_std=(w.input_std / k).astype(np.float32), w1=(w.w1 / k).astype(np.float32))


# ---- header text --------------------------------------------------------------------------------

def c_float(v: float) -> str:
    """A float literal that gives back the same float32."""
    text = f"{float(np.float32(v)):.9g}"
    if "e" not in text and "." not in text:
        text += ".0"
    return text + "f"


def _rows(values: list[str], per_line: int, indent: str = "    ") -> str:
    lines = [", ".join(values[i:i + per_line]) for i in range(0, len(values), per_line)]
    return ",\n".join(indent + line for line in lines)


def _array(c_type: str, name: str, values: np.ndarray, fmt, per_line: int) -> str:  # type: ignore[no-untyped-def]
    flat = [fmt(v) for v in np.asarray(values).ravel()]
    return f"static const {c_type} {name}[{len(flat)}] = {{\n{_rows(flat, per_line)}\n}};\n"


def layer_stream(layer: QuantisedLayer) -> np.ndarray:
    """A layer as the kernel reads it, front to back, one int32 word at a time: per row the
    accumulator's start B_i, the int16 weights two to a word (SMLAD and SMLAWB/SMLAWT take such
    pairs; little-endian, the first in the low half) and the multiplier M_i. One pointer walks it:
    LDM blocks take the weights, and the row's constants need no second pointer (docs/firmware.md)."""
    q = layer.q.astype(np.int64)
    if q.shape[1] % 2:
        raise ExportError("the kernel reads weights in pairs: a layer needs an even number of inputs")
    pairs = q[:, 1::2] * 65536 + (q[:, 0::2] & 0xFFFF)  # the int32 the two int16 halves make
    return np.column_stack([layer.bias, pairs, layer.mult]).astype(np.int64)


def paired_rows(qm: QuantisedGainMlp) -> bool:
    """8-bit weights: layers 2 and 3 are stored two rows to a halfword (pair_stream)."""
    return qm.bits == 8


def pair_stream(layer: QuantisedLayer) -> np.ndarray:
    """Layers 2 and 3 with 8-bit weights, rows 2p (lo) and 2p+1 (hi) together: per pair the
    accumulators' starts B_lo and 2^8 B_hi + B_lo (64 bits, low word first), then per input pair
    one word of two int16 halves h_j = 2^8 q_hi,j + q_lo,j (exact in int16: |q| <= 127), then
    M_lo and M_hi. SMLALD sums a_j h_j = 2^8 S_hi + S_lo (64 bits, no overflow) and SXTB16 of the
    same word gives the q_lo (the low bytes, sign-extended) for SMLAD: S_hi = (that sum - S_lo) / 2^8
    exactly, so the sums are those of the int16 stream (docs/firmware.md, "the gain kernel")."""
    q = layer.q.astype(np.int64)
    if q.shape[0] % 2 or q.shape[1] % 2:
        raise ExportError("the paired kernel reads rows and inputs in pairs: a layer needs even sizes")
    if np.abs(q).max() > 127:
        raise ExportError("the paired kernel holds two 8-bit weights in an int16: |q| must be <= 127")
    lo, hi = q[0::2], q[1::2]
    h = hi * 256 + lo  # (pairs, inputs), int16 values
    words = h[:, 1::2] * 65536 + (h[:, 0::2] & 0xFFFF)
    b_lo, b_hi = layer.bias[0::2].astype(np.int64), layer.bias[1::2].astype(np.int64)
    start = b_hi * 256 + b_lo
    start_lo = start & 0xFFFFFFFF
    start_lo = np.where(start_lo >= 2 ** 31, start_lo - 2 ** 32, start_lo)  # as int32
    start_hi = start >> 32
    m_lo, m_hi = layer.mult[0::2], layer.mult[1::2]
    return np.column_stack([b_lo, start_lo, start_hi, words, m_lo, m_hi]).astype(np.int64)


def gain_header(qm: QuantisedGainMlp, source_name: str, source_sha256: str) -> str:
    """firmware/generated/gain_mlp.h: dims, normalisation, gain range, the kernel's weights and
    constants (learn/gain_kernel.py), the sigmoid table, and the float weights (build option)."""
    w = qm.source
    scheme = "per-channel" if qm.per_channel else "per-tensor"
    out = [
        "/* Generated by `host-tool export` (host/wmrfil/learn/export.py); do not edit, regenerate.",
        f" * Source: {source_name}, sha256 {source_sha256}",
        f" * Weights: {qm.bits}-bit symmetric, one scale {scheme.replace('-', ' ')}, stored as "
        + ("int16 in layer 1, two rows to an int16 in layers 2 and 3 " if paired_rows(qm) else "int16 ")
        + "(docs/export.md).",
        " * The integer kernel (learn/gain_kernel.py, core/nn_gains.c; docs/firmware.md), row i of layer l:",
        " *     acc_i = bias_i + sum_j w_ij a_j   (layer 1: sum_j floor(w_ij x_q_j / 2^16))",
        " *     t_i = floor(acc_i mult_i / 2^SHIFTl),  a_i = sigmoid table at t_i / 2^16, interpolated",
        " * Float weights (WMR_GAIN_MLP_FLOAT defined): z_i = bias_f_i + sum_j w_f_ij x_j.",
        " * Model: x_n = (x - input_mean) / input_std; h1 = sig(L1 x_n); h2 = sig(L2 h1);",
        " *        k = gain_min + (gain_max - gain_min) sig(L3 h2). Included by core/nn_gains.c only. */",
        "#ifndef WMR_GENERATED_GAIN_MLP_H",
        "#define WMR_GENERATED_GAIN_MLP_H",
        "",
        "#include <stdint.h>",
        "",
        f"#define GAIN_MLP_N_INPUTS {N_INPUTS}",
        f"#define GAIN_MLP_N_HIDDEN {N_HIDDEN}",
        f"#define GAIN_MLP_N_OUTPUTS {N_OUTPUTS}",
        f"#define GAIN_MLP_WEIGHT_BITS {qm.bits}",
        f"#define GAIN_MLP_PER_CHANNEL {int(qm.per_channel)}",
        f"#define GAIN_MLP_INPUT_FRAC_BITS {gk.INPUT_FRAC_BITS}",
        f"#define GAIN_MLP_INPUT_LIMIT {c_float(float(gk.INPUT_LIMIT))}",
        f"#define GAIN_MLP_T_FRAC_BITS {gk.T_FRAC_BITS}",
        f"#define GAIN_MLP_T_LIMIT {gk.T_LIMIT}",
        f"#define GAIN_MLP_SIG_FRAC_BITS {gk.SIG_FRAC_BITS}",
        f"#define GAIN_MLP_SIG_ENTRIES {gk.SIG_ENTRIES}",
        f"#define GAIN_MLP_ACT_ONE {gk.ACT_ONE}",
        *(f"#define GAIN_MLP_SHIFT{n} {layer.shift}" for n, layer in enumerate(qm.layers, start=1)),
        f"#define GAIN_MLP_PAIRED_ROWS {int(paired_rows(qm))}",
        "",
        _array("float", "gain_mlp_input_mean", w.input_mean, c_float, 6),
        _array("float", "gain_mlp_input_std", w.input_std, c_float, 6),
        _array("float", "gain_mlp_gain_min", w.gain_min, c_float, 6),
        _array("float", "gain_mlp_gain_max", w.gain_max, c_float, 6),
        "",
        "#ifndef WMR_GAIN_MLP_FLOAT",
        f"/* (sigmoid(z) - 0.5) 2^16 at z = -16 + k / {1 << gk.SIG_STEP_BITS} */",
        _array("int16_t", "gain_mlp_sigmoid", gk.sigmoid_table(), str, 16),
    ]
    for n, layer in enumerate(qm.layers, start=1):
        if n > 1 and paired_rows(qm):
            out.append(f"/* layer {n}, two rows at a time: B_lo, 2^8 B_hi + B_lo (64 bits), per input pair "
                       "h_2j | h_2j+1 << 16 with h_j = 2^8 w_hi,j + w_lo,j, M_lo, M_hi */")
            out.append(_array("int32_t", f"gain_mlp_layer{n}", pair_stream(layer), str, 8))
            continue
        out.append(f"/* layer {n}, row by row: B_i, the weights in pairs (w_i,2j in the low half, w_i,2j+1 in "
                   "the high one), M_i */")
        out.append(_array("int32_t", f"gain_mlp_layer{n}", layer_stream(layer), str, 8))
    out.append("#else /* float weights, as in the ONNX file */")
    for n, (w_name, b_name) in enumerate(LAYERS, start=1):
        out.append(_array("float", f"gain_mlp_w{n}_f", getattr(w, w_name), c_float, 6))
        out.append(_array("float", f"gain_mlp_b{n}_f", getattr(w, b_name), c_float, 6))
    out += ["#endif", "", "#endif", ""]
    return "\n".join(out)


def mrac_header(constants: dict[str, object]) -> str:
    """firmware/generated/mrac_constants.h from MracDesign.constants(ts): the compile-time defaults."""
    def matrix(m: object) -> str:
        rows = np.asarray(m, dtype=np.float64)
        # solver round-off (1e-17 off the diagonal, -0.0) must not make the header differ by machine
        rows = np.where(np.abs(rows) < 1e-9 * max(1.0, float(np.abs(rows).max())), 0.0, rows)
        return "{" + ", ".join("{" + ", ".join(c_float(v) for v in row) + "}" for row in rows) + "}"
    c = constants
    return "\n".join([
        "/* Generated by tools/gen_mrac_header.py from MracDesign.constants() (host/wmrfil/controllers/",
        " * mrac.py, default MracGains); do not edit, regenerate. Defaults of core/mrac.c's parameters:",
        " * gamma, sigma and the mode are also run-time parameters (protocol mrac_gamma, mrac_sigma,",
        " * mrac_mode). Matrices are row-major initialisers for float[2][2]. */",
        "#ifndef WMR_GENERATED_MRAC_CONSTANTS_H",
        "#define WMR_GENERATED_MRAC_CONSTANTS_H",
        "",
        f"#define WMR_MRAC_DEFAULT_TS {c_float(c['ts'])}  /* s */",  # type: ignore[arg-type]
        f"#define WMR_MRAC_DEFAULT_K_LQR {matrix(c['k_lqr'])}",
        f"#define WMR_MRAC_DEFAULT_A_M {matrix(c['a_m'])}",
        f"#define WMR_MRAC_DEFAULT_P {matrix(c['p'])}",
        f"#define WMR_MRAC_DEFAULT_GAMMA_W {c_float(c['gamma_w'])}",  # type: ignore[arg-type]
        f"#define WMR_MRAC_DEFAULT_GAMMA_R {c_float(c['gamma_r'])}",  # type: ignore[arg-type]
        f"#define WMR_MRAC_DEFAULT_SIGMA {c_float(c['sigma'])}  /* 1/s */",  # type: ignore[arg-type]
        f"#define WMR_MRAC_DEFAULT_BETA_MAX {c_float(c['beta_max'])}",  # type: ignore[arg-type]
        f"#define WMR_MRAC_DEFAULT_MODE {int(c['modification'])}  /* 0 off, 1 sigma, 2 projection */",  # type: ignore[call-overload]
        f"#define WMR_MRAC_DEFAULT_NORMALISE {int(c['normalise'])}",  # type: ignore[call-overload]
        f"#define WMR_MRAC_DEFAULT_HEDGE {int(c['hedge'])}",  # type: ignore[call-overload]
        "/* 1: the reference model's feed-forward is the path's displacement (ProposedOptions.exact_feedforward);",
        " * 0: the paper's Euler step, Ts r (the firmware runs ProposedOptions.paper()). A build may override it",
        " * (-DWMR_MRAC_DEFAULT_EXACT_FEEDFORWARD=1: tools/tracking_accuracy.py --fil). */",
        "#ifndef WMR_MRAC_DEFAULT_EXACT_FEEDFORWARD",
        f"#define WMR_MRAC_DEFAULT_EXACT_FEEDFORWARD {int(c['exact_feedforward'])}",  # type: ignore[call-overload]
        "#endif",
        "",
        "#endif",
        "",
    ])


def proposed_options_header(law_hedge: bool, dead_zone_m: float, exact_feedforward: bool, source: str) -> str:
    """proposed_options.h: the compile-time defaults of the ProposedOptions deviations the C core
    has as parameters (core/proposed_ctl.h law_hedge; core/mrac.h dead_zone_m, exact_feedforward).
    The committed one (tools/gen_mrac_header.py) is the paper's; a firmware built for `proposed` on
    a robot gets the improved options' (fil/controller_build.py). lx is a run-time parameter
    (protocol lx, ly). exact_feedforward is given only when on: mrac_constants.h's default (0,
    overridable with -DWMR_MRAC_DEFAULT_EXACT_FEEDFORWARD=1) applies otherwise."""
    return "\n".join([
        f"/* Generated by {source}; do not edit, regenerate.",
        " * The proposed controller's options compiled into core/proposed_ctl.c and core/mrac.c",
        " * (docs/controller.md, \"The improved controller\"): 0, 0 and no exact feed-forward are the",
        " * paper's configuration. Included before mrac_constants.h. */",
        "#ifndef WMR_GENERATED_PROPOSED_OPTIONS_H",
        "#define WMR_GENERATED_PROPOSED_OPTIONS_H",
        "",
        f"#define WMR_PROPOSED_DEFAULT_LAW_HEDGE {int(law_hedge)}",
        f"#define WMR_PROPOSED_DEFAULT_DEAD_ZONE_M {c_float(dead_zone_m)}  /* m */",
        *(["#ifndef WMR_MRAC_DEFAULT_EXACT_FEEDFORWARD", "#define WMR_MRAC_DEFAULT_EXACT_FEEDFORWARD 1", "#endif"]
          if exact_feedforward else []),
        "",
        "#endif",
        "",
    ])


# ---- the C inference, compiled and run -----------------------------------------------------------

def compile_core_library(out: Path, header_dir: Path | None = None, float_weights: bool = False,
                         target: str = "gainlib") -> Path:
    """A firmware/Makefile library target (`gainlib`: the gain MLP; `corelib`: all of core/), its
    sources and flags chosen by the Makefile alone, with gain_mlp.h taken from header_dir first;
    built under out's folder, copied to out."""
    if shutil.which("make") is None or (shutil.which("gcc") is None and shutil.which("cc") is None):
        raise ExportError("make and a C compiler (gcc) are needed: the export measures the error of the C "
                          "inference (tools/bootstrap installs them)")
    firmware = firmware_dir()
    if not (firmware / "Makefile").is_file():
        raise ExportError(f"firmware sources not found: {firmware / 'Makefile'}")
    build = Path(out).resolve().parent / f"{Path(out).stem}-build"
    cmd = ["make", "-s", "-C", str(firmware), target, f"BUILD={build}",
           *([f"GAIN_HEADER_DIR={Path(header_dir).resolve()}"] if header_dir else []),
           *(["GAIN_MLP_FLOAT=1"] if float_weights else [])]
    proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        raise ExportError(f"compiling the C inference failed:\n{(proc.stderr or proc.stdout).strip()}")
    shutil.copyfile(build / "lib" / {"gainlib": "libwmrgain.so", "corelib": "libwmrcore.so"}[target], out)
    return Path(out)


class CGainModel:
    """wmr_nn_gains_infer from a compiled library, with `forward((n, 6)) -> (n, 2)`."""

    def __init__(self, library: Path) -> None:
        self._lib = ctypes.CDLL(str(library))
        self._infer = self._lib.wmr_nn_gains_infer
        self._infer.restype = ctypes.c_bool
        self._infer.argtypes = [ctypes.POINTER(ctypes.c_float), ctypes.POINTER(ctypes.c_float)]

    def forward(self, x: np.ndarray) -> np.ndarray:
        x32 = np.ascontiguousarray(np.asarray(x, dtype=np.float32).reshape(-1, N_INPUTS))
        out = np.empty((x32.shape[0], N_OUTPUTS), dtype=np.float32)
        fp = ctypes.POINTER(ctypes.c_float)
        for i in range(x32.shape[0]):
            self._infer(x32[i].ctypes.data_as(fp), out[i].ctypes.data_as(fp))
        return out.astype(np.float64)


def error_test_set(w: GainMlpWeights, n: int = 10000, seed: int = 1234) -> np.ndarray:
    """The error test set (n, 6), like learn/situations.py draws: reference points over the data's
    mean +- 2 std, any path heading, the point h 0.3 m (sigma) off it, the heading 0.5 rad (sigma)
    off the path's; headings wrapped."""
    rng = np.random.default_rng(seed)
    mean, std = w.input_mean.astype(np.float64), w.input_std.astype(np.float64)
    ref = mean[:2] + std[:2] * rng.uniform(-2.0, 2.0, (n, 2))
    psi_ref = rng.uniform(-np.pi, np.pi, n)
    h = ref + rng.normal(0.0, 0.3, (n, 2))
    psi = psi_ref + rng.normal(0.0, 0.5, n)
    wrap = lambda a: np.pi - np.mod(np.pi - a, 2 * np.pi)  # noqa: E731
    return np.column_stack([ref, wrap(psi_ref), h, wrap(psi)]).astype(np.float32).astype(np.float64)


@dataclass(frozen=True)
class GainError:
    """|C gains - float model gains| over the test set, in 1/s and as a fraction of the gain range."""

    max_abs: float
    mean_abs: float
    gain_range: float
    samples: int

    @property
    def max_fraction(self) -> float:
        return self.max_abs / self.gain_range

    @property
    def mean_fraction(self) -> float:
        return self.mean_abs / self.gain_range

    def describe(self) -> str:
        return (f"max {self.max_abs:.4g} 1/s ({100 * self.max_fraction:.3g} % of the gain range "
                f"{self.gain_range:.4g}), mean {self.mean_abs:.4g} 1/s ({100 * self.mean_fraction:.3g} %) "
                f"over {self.samples} test inputs")


def gain_error(c_model: CGainModel, w: GainMlpWeights, x: np.ndarray) -> GainError:
    err = np.abs(c_model.forward(x) - w.forward(x))
    span = float(np.min(w.gain_max.astype(np.float64) - w.gain_min))
    return GainError(float(err.max()), float(err.mean()), span, int(x.shape[0]))


def measure_header(header_text: str, w: GainMlpWeights, x: np.ndarray, float_weights: bool = False) -> GainError:
    """Compile core/nn_gains.c against this header text and measure its gains against w.forward."""
    with tempfile.TemporaryDirectory(prefix="wmr-export-") as tmp:
        d = Path(tmp)
        (d / "gain_mlp.h").write_text(header_text)
        lib = compile_core_library(d / "libnn_gains.so", header_dir=d, float_weights=float_weights)
        return gain_error(CGainModel(lib), w, x)


@dataclass(frozen=True)
class ExportResult:
    header: Path
    bits: int
    per_channel: bool
    error: GainError
    weight_bytes: int


def render_gain_header(model: Path, bits: int, per_channel: bool = True) -> tuple[str, QuantisedGainMlp]:
    """The header text for a model file (ModelFileError names a missing, unreadable or wrong model)."""
    w = read_onnx(model)
    qm = quantise(w, bits, per_channel)
    sha = hashlib.sha256(model.read_bytes()).hexdigest()
    return gain_header(qm, model.name, sha), qm


def export(model: Path | None = None, bits: int = 8, out: Path | None = None, per_channel: bool = True,
           samples: int = 10000) -> ExportResult:
    """Write the header (default: the firmware's) and measure the C inference built from it
    against the float model (default: the committed one)."""
    model = model or model_path()
    out = out or generated_header(GAIN_HEADER)
    text, qm = render_gain_header(Path(model), bits, per_channel)
    error = measure_header(text, qm.source, error_test_set(qm.source, samples))
    out = Path(out)
    if not out.parent.is_dir():
        raise ExportError(f"{out}: no such directory {out.parent}")
    try:
        out.write_text(text)
    except OSError as exc:
        raise ExportError(f"{out}: cannot write the header ({exc.strerror})") from None
    n_weights = sum(layer.q.size for layer in qm.layers)
    n_rows = sum(layer.scale.size for layer in qm.layers)
    # int16 weights, an int32 bias and multiplier per row, the int16 sigmoid table; paired rows
    # (8 bits): layers 2 and 3 take a byte a weight and one more word (the 64-bit start) a pair
    weight_bytes = n_weights * 2 + n_rows * 8 + gk.SIG_ENTRIES * 2
    if paired_rows(qm):
        weight_bytes -= sum(la.q.size - 2 * la.q.shape[0] for la in qm.layers[1:])
    return ExportResult(out, bits, per_channel, error, weight_bytes)


def firmware_gain_model(header: Path | None = None, model: Path | None = None) -> gk.FirmwareGainKernel:
    """The network the firmware computes: the model quantised as `header` says (its bits and scale
    scheme), in the firmware's integer arithmetic with `.forward`, for the Python twin of the firmware. The header must
    have been exported from `model` (tests/export checks the committed pair)."""
    header = header or generated_header(GAIN_HEADER)
    model = model or model_path()
    text = Path(header).read_text()
    bits = re.search(r"#define GAIN_MLP_WEIGHT_BITS (\d+)", text)
    per_channel = re.search(r"#define GAIN_MLP_PER_CHANNEL (\d)", text)
    sha = re.search(r"sha256 ([0-9a-f]{64})", text)
    if not bits or not per_channel or not sha:
        raise ExportError(f"{header}: not a header written by `host-tool export`")
    if sha.group(1) != hashlib.sha256(Path(model).read_bytes()).hexdigest():
        raise ExportError(f"{header} was exported from another model than {model}: run `host-tool export`")
    return quantise(read_onnx(model), int(bits.group(1)), per_channel.group(1) == "1").kernel()
