"""The committed gain model's training time (recorded in models/gain_mlp.json when it was
trained) and its numpy inference time per sample (tools/bench_training.py's per_sample_us)."""
from __future__ import annotations

import json
from dataclasses import dataclass

import numpy as np

from .firmware_cost import BenchError
from ..resources import project_path
from .tools_import import load_tool


@dataclass(frozen=True)
class TrainingFigures:
    training_s: float
    epochs: int
    samples: int
    inference_us: float  # numpy forward pass, one sample per call


def measure_training(min_time: float) -> TrainingFigures:
    from ..learn.onnx_io import read_onnx
    models = project_path("models")
    try:
        meta = json.loads((models / "gain_mlp.json").read_text())
        training_s = float(meta["training_time_s"])
    except (OSError, ValueError, KeyError) as exc:
        raise BenchError(f"models/gain_mlp.json has no training time: {exc}") from None
    weights = read_onnx(models / "gain_mlp.onnx")
    x = np.random.default_rng(0).normal(0, 1, (1, 6)) * np.asarray(weights.input_std) + np.asarray(weights.input_mean)
    us = load_tool("bench_training").per_sample_us(weights.forward, x, min_time=min_time)
    return TrainingFigures(training_s, int(meta.get("epochs", 0)), int(meta.get("samples", 0)), us)
