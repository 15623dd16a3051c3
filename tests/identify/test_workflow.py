"""README "Your robot", end to end on the emulated robot: identify run -> identify fit -> train
--robot (short) -> export --robot -> the exported firmware built and tracking the circle. Runs in
a copy of the project (WMR_ROOT) so the committed model and header stay as they are."""
from __future__ import annotations

import json
import shutil

import pytest

from wmrfil.cli import main
from wmrfil.resources import project_root

# the exported firmware, trained for 2 epochs on 30 situations, on the emulated robot of the
# identified file: the circle's final error (30 s). The committed model reaches 0.017 m on
# table2 and this chain 0.016 m (a barely trained network still tracks: the MRAC does the work); the bound
# catches a firmware that does not track (the error starts at 1 m).
FINAL_ERROR_BOUND_M = 0.05


@pytest.fixture
def project_copy(tmp_path, monkeypatch):
    root = project_root()
    copy = tmp_path / "project"
    skip = shutil.ignore_patterns("build", "__pycache__", "*.o", "*.d")
    for rel in ("protocol", "models", "firmware", "tools"):
        shutil.copytree(root / rel, copy / rel, ignore=skip)
    monkeypatch.setenv("WMR_ROOT", str(copy))
    return copy


def test_log_to_firmware_on_the_emulated_robot(project_copy, tmp_path, capsys):
    log, robot = tmp_path / "table2.csv", tmp_path / "table2-id.toml"
    assert main(["identify", "run", "--robot", "table2", "--duration", "30", "--quiet", "--log", str(log)]) == 0
    assert main(["identify", "fit", str(log), "--out", str(robot)]) == 0
    assert main(["train", "--robot", str(robot), "--epochs", "2", "--samples", "30", "--out",
                 str(project_copy / "models")]) == 0
    meta = json.loads((project_copy / "models" / "gain_mlp.json").read_text())
    assert meta["robot"]["name"] == "table2-id"
    assert main(["export", "--robot", str(robot)]) == 0
    capsys.readouterr()
    # proposed-paper runs the firmware as exported (firmware/generated/: this network, this robot's
    # parameters); the default `proposed` would build the improved controller from models/<robot>/
    assert main(["track", "circle", "--robot", str(robot), "--controller", "proposed-paper", "--json", "--quiet"]) == 0
    out = capsys.readouterr()
    assert "trained for" not in out.err  # the model is the identified robot's
    row = json.loads(out.out)[0]
    assert row["robot"] == "table2-id" and row["steps"] == 300
    print(f"[workflow] table2-id: final {row['final_error_m']:.4f} m, last 10 s RMS {row['rms_last10_m']:.4f} m")
    assert row["final_error_m"] < FINAL_ERROR_BOUND_M
