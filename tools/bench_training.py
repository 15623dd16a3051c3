#!/usr/bin/env python3
"""Benchmark of the gain network: training time of the committed model, inference time per sample.

    PYTHONPATH=host .venv/bin/python tools/bench_training.py [--model-dir models] [--retrain]

The training time is the one recorded in the model's metadata when it was trained; --retrain
trains it again with the recorded mode, seed, epochs and samples, times it, and checks the result
is the committed model bit for bit. Inference is timed for the numpy forward pass (what the
simulator's proposed controller uses), onnxruntime and torch, one sample per call and 1000 per call.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "host"))


def per_sample_us(fn, x: np.ndarray, min_time: float = 0.3) -> float:  # type: ignore[no-untyped-def]
    fn(x)
    calls, start = 0, time.perf_counter()
    while time.perf_counter() - start < min_time:
        fn(x)
        calls += 1
    return (time.perf_counter() - start) / (calls * len(x)) * 1e6


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model-dir", default=str(Path(__file__).resolve().parents[1] / "models"))
    parser.add_argument("--retrain", action="store_true")
    args = parser.parse_args()
    import torch

    from wmrfil.learn.gain_model import GainMLP
    from wmrfil.learn.onnx_io import OrtGainModel, read_onnx
    from wmrfil.learn.train import TrainConfig, train

    torch.set_num_threads(1)
    model_dir = Path(args.model_dir)
    meta = json.loads((model_dir / "gain_mlp.json").read_text())
    print(f"committed model: mode {meta['mode']}, seed {meta['seed']}, {meta['samples']} samples, "
          f"{meta['epochs']} epochs")
    print(f"training time (recorded): {meta['training_time_s']:.1f} s"
          + (f" (gain search {meta['search_time_s']:.1f} s)" if "search_time_s" in meta else ""))
    weights = read_onnx(model_dir / "gain_mlp.onnx")
    if args.retrain:
        start = time.monotonic()
        result = train(TrainConfig(mode=meta["mode"], seed=meta["seed"], epochs=meta["epochs"],
                                   samples=meta["samples"]))
        same = all(np.array_equal(getattr(result.model.weights(), n), getattr(weights, n))
                   for n in ("w1", "b1", "w2", "b2", "w3", "b3"))
        print(f"training time (measured now): {time.monotonic() - start:.1f} s; identical to the committed "
              f"model: {'yes' if same else 'NO'}")
    ort = OrtGainModel(model_dir / "gain_mlp.onnx")
    net = GainMLP.from_weights(weights).eval()

    def torch_forward(x: np.ndarray) -> np.ndarray:
        with torch.no_grad():
            return net(torch.as_tensor(x, dtype=torch.float32)).numpy()

    rng = np.random.default_rng(0)
    for batch in (1, 1000):
        x = rng.normal(0, 1, (batch, 6)) * np.asarray(weights.input_std) + np.asarray(weights.input_mean)
        print(f"inference per sample, batch {batch:4d}: numpy {per_sample_us(weights.forward, x):7.2f} us, "
              f"onnxruntime {per_sample_us(ort.forward, x):7.2f} us, torch {per_sample_us(torch_forward, x):7.2f} us")
    return 0


if __name__ == "__main__":
    sys.exit(main())
