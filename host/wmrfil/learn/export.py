"""The gain MLP as a C header for the firmware: symmetric weight quantisation, header text, and the
error of the quantised C inference (compiled and run, never imitated in Python).

Scheme (docs/export.md gives the measured reasons):

* Only W and b are quantised. The input normalisation, the hidden and output sigmoids and the
  affine gain map stay in float, so the gains cannot leave [gain_min, gain_max].
* W: symmetric, q = round(W / s) in [-Q, Q], Q = 2^(bits-1) - 1 (127 or 32767), one scale s per
  output channel (row of W; `per_channel=False`: one per tensor, written out per row too, so the
  C code is the same). Zero point 0, as TFLite's int8 weights.
* b: int32 at the row's scale, qb = round(b / s) (TFLite's bias scale = input scale x weight
  scale, with the float activations' scale 1). |qb| < 2^24, so the C float conversion is exact.
* C inference per layer: z_i = s_i * (qb_i + sum_j q_ij x_j), float accumulation (the F4 has an
  FPU); `dequantised()` is the same model in numpy, for the Python twin of the firmware.
"""
from __future__ import annotations

import ctypes
import hashlib
import re
import shutil
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import WmrError
from ..resources import firmware_dir, generated_header, model_path
from .onnx_io import read_onnx
from .weights import N_HIDDEN, N_INPUTS, N_OUTPUTS, GainMlpWeights

GAIN_HEADER = "gain_mlp.h"  # under firmware/generated/ (resources.generated_header)
MRAC_HEADER = "mrac_constants.h"
LAYERS = (("w1", "b1"), ("w2", "b2"), ("w3", "b3"))
SUPPORTED_BITS = (8, 16)
EXACT_INT_IN_FLOAT32 = 2 ** 24


class ExportError(WmrError):
    """The export cannot go on (no C compiler, a bias out of range, ...); the message says why."""


@dataclass(frozen=True)
class QuantisedLayer:
    q: np.ndarray  # (out, in) int32 values in [-Q, Q]
    scale: np.ndarray  # (out,) float32
    bias: np.ndarray  # (out,) int32, at the row's scale

    def dequantised(self) -> tuple[np.ndarray, np.ndarray]:
        """(W, b) as float64 that the C code computes with."""
        s = self.scale.astype(np.float64)
        return self.q * s[:, None], self.bias * s


@dataclass(frozen=True)
class QuantisedGainMlp:
    source: GainMlpWeights
    bits: int
    per_channel: bool
    layers: tuple[QuantisedLayer, QuantisedLayer, QuantisedLayer]

    def dequantised(self) -> GainMlpWeights:
        """The quantised model as float weights (what the firmware computes, up to float32 rounding)."""
        wb = [layer.dequantised() for layer in self.layers]
        s = self.source
        return GainMlpWeights(s.input_mean, s.input_std, *(np.asarray(a, dtype=np.float64) for pair in wb
                                                             for a in pair), s.gain_min, s.gain_max)


def quantise(w: GainMlpWeights, bits: int = 8, per_channel: bool = True) -> QuantisedGainMlp:
    """Symmetric quantisation of W (per output channel or per tensor) and of b at W's scale."""
    if bits not in SUPPORTED_BITS:
        raise ExportError(f"weight bits must be one of {SUPPORTED_BITS}, got {bits}")
    q_max = 2 ** (bits - 1) - 1
    layers = []
    for w_name, b_name in LAYERS:
        weight = np.asarray(getattr(w, w_name), dtype=np.float64)
        bias = np.asarray(getattr(w, b_name), dtype=np.float64)
        peak = np.abs(weight).max(axis=1) if per_channel else np.full(weight.shape[0], np.abs(weight).max())
        scale = np.where(peak > 0, peak / q_max, 1.0).astype(np.float32)
        s = scale.astype(np.float64)[:, None]
        q = np.clip(np.rint(weight / s), -q_max, q_max).astype(np.int32)
        qb = np.rint(bias / s[:, 0])
        if np.any(np.abs(qb) >= EXACT_INT_IN_FLOAT32):
            raise ExportError(f"{b_name}: a bias is over 2^24 weight steps; the model cannot be quantised at "
                              f"{bits} bits this way")
        layers.append(QuantisedLayer(q, scale, qb.astype(np.int32)))
    return QuantisedGainMlp(w, bits, per_channel, (layers[0], layers[1], layers[2]))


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


def gain_header(qm: QuantisedGainMlp, source_name: str, source_sha256: str) -> str:
    """firmware/generated/gain_mlp.h: dims, normalisation, gain range, quantised and float weights."""
    w = qm.source
    wtype = "int8_t" if qm.bits == 8 else "int16_t"
    scheme = "per-channel" if qm.per_channel else "per-tensor"
    out = [
        "/* Generated by `host-tool export` (host/wmrfil/learn/export.py); do not edit, regenerate.",
        f" * Source: {source_name}, sha256 {source_sha256}",
        f" * Weights: {qm.bits}-bit symmetric, one scale {scheme.replace('-', ' ')} (docs/export.md);",
        " * biases int32 at their row's scale. Layer l computes, for output i,",
        " *     z_i = scale_i * (bias_i + sum_j w_ij x_j)     (quantised)",
        " *     z_i = bias_f_i + sum_j w_f_ij x_j              (WMR_GAIN_MLP_FLOAT defined)",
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
        "",
        f"typedef {wtype} gain_mlp_weight_t;",
        "",
        _array("float", "gain_mlp_input_mean", w.input_mean, c_float, 6),
        _array("float", "gain_mlp_input_std", w.input_std, c_float, 6),
        _array("float", "gain_mlp_gain_min", w.gain_min, c_float, 6),
        _array("float", "gain_mlp_gain_max", w.gain_max, c_float, 6),
        "",
        "#ifndef WMR_GAIN_MLP_FLOAT",
    ]
    for n, layer in enumerate(qm.layers, start=1):
        out.append(_array("gain_mlp_weight_t", f"gain_mlp_w{n}", layer.q, str, 16 if qm.bits == 8 else 12))
        out.append(_array("float", f"gain_mlp_scale{n}", layer.scale, c_float, 6))
        out.append(_array("int32_t", f"gain_mlp_b{n}", layer.bias, str, 10))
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
        "",
        "#endif",
        "",
    ])


# ---- the C inference, compiled and run -----------------------------------------------------------

CORE_SOURCES = ("nn_gains.c",)


def compile_core_library(out: Path, header_dir: Path | None = None, float_weights: bool = False,
                         sources: tuple[str, ...] = CORE_SOURCES) -> Path:
    """firmware/core sources as a shared library (firmware/Makefile's corelib target, its flags),
    with gain_mlp.h taken from header_dir first; built under out's folder, copied to out."""
    if shutil.which("make") is None or (shutil.which("gcc") is None and shutil.which("cc") is None):
        raise ExportError("make and a C compiler (gcc) are needed: the export measures the error of the C "
                          "inference (tools/bootstrap installs them)")
    firmware = firmware_dir()
    missing = [s for s in sources if not (firmware / "core" / s).is_file()]
    if missing:
        raise ExportError(f"firmware sources not found: {', '.join(str(firmware / 'core' / s) for s in missing)}")
    build = Path(out).resolve().parent / f"{Path(out).stem}-build"
    cmd = ["make", "-s", "-C", str(firmware), "corelib", f"BUILD={build}",
           "CORELIB_SRC=" + " ".join(f"core/{s}" for s in sources),
           *([f"GAIN_HEADER_DIR={Path(header_dir).resolve()}"] if header_dir else []),
           *(["GAIN_MLP_FLOAT=1"] if float_weights else [])]
    proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        raise ExportError(f"compiling the C inference failed:\n{(proc.stderr or proc.stdout).strip()}")
    shutil.copyfile(build / "lib" / "libwmrcore.so", out)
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
    psi_r = rng.uniform(-np.pi, np.pi, n)
    h = ref + rng.normal(0.0, 0.3, (n, 2))
    psi = psi_r + rng.normal(0.0, 0.5, n)
    wrap = lambda a: np.pi - np.mod(np.pi - a, 2 * np.pi)  # noqa: E731
    return np.column_stack([ref, wrap(psi_r), h, wrap(psi)]).astype(np.float32).astype(np.float64)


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
    weight_bytes = n_weights * bits // 8 + n_rows * 8  # weights + a float scale and an int32 bias per row
    return ExportResult(out, bits, per_channel, error, weight_bytes)


def firmware_gain_model(header: Path | None = None, model: Path | None = None) -> GainMlpWeights:
    """The network the firmware computes: the model quantised as `header` says (its bits and scale
    scheme), as float weights with `.forward`, for the Python twin of the firmware. The header must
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
    return quantise(read_onnx(model), int(bits.group(1)), per_channel.group(1) == "1").dequantised()
