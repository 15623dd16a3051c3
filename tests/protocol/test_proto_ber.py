"""Bit errors at a rate of 1e-3: no corrupted frame is accepted, and exactly the frames the
errors did not touch come through (C over 3e5 frames; the Python decoder on the same stream)."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

from proto_helpers import make

from wmrfil.protocol import FrameDecoder


def run_ber(build: Path, frames: int, ber: float, seed: int, dump: Path | None = None) -> dict:
    args = [str(build / "ber_test"), str(frames), str(ber), str(seed)]
    if dump is not None:
        args.append(str(dump))
    result = subprocess.run(args, capture_output=True, text=True, check=True)
    return json.loads(result.stdout)


def test_ber_1e3_c_decoder(c_build: Path) -> None:
    make("ber", c_build)
    r = run_ber(c_build, 300_000, 1e-3, 11)
    assert r["frames"] >= 100_000
    assert r["bits_flipped"] > 0.5 * r["bits"] * 1e-3
    assert r["corrupted_accepted"] == 0
    # exactly the untouched frames come through ...
    assert r["accepted"] == r["predicted_exact"]
    # ... and that count matches the expectation from the frame lengths alone
    assert abs(r["accepted"] - r["expected_ok"]) < 5 * r["expected_sd"]
    dropped = r["frames"] - r["accepted"]
    assert dropped > 10_000  # the errors did bite
    assert r["crc_errors"] > 0 and r["malformed"] > 0


def test_ber_1e3_python_decoder_same_stream(c_build: Path, tmp_path: Path) -> None:
    make("ber", c_build)
    dump = tmp_path / "stream.bin"
    r = run_ber(c_build, 100_000, 1e-3, 12, dump)
    dec = FrameDecoder()
    frames = dec.feed(dump.read_bytes())
    stats = vars(dec.stats)
    assert len(frames) == r["accepted"] == r["predicted_exact"]
    assert r["corrupted_accepted"] == 0
    for key in ("frames_ok", "crc_errors", "malformed", "unknown_msg", "version_errors", "bytes_dropped"):
        assert stats[key] == r[key], key


def test_heavier_errors_still_accept_nothing_corrupted(c_build: Path) -> None:
    make("ber", c_build)
    r = run_ber(c_build, 100_000, 1e-2, 13)
    assert r["corrupted_accepted"] == 0 and r["accepted"] == r["predicted_exact"]
