"""A wheel built from the repo installs in a fresh venv and runs without the checkout: the model,
the firmware headers and the protocol definition come from the wheel's own copy.

Kept fast: the wheel is built without build isolation (the project venv's setuptools) and the
fresh venv borrows the project venv's installed dependencies through a .pth file instead of
installing torch again; nothing is downloaded."""
from __future__ import annotations

import json
import os
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def _run(argv: list[str], cwd: Path, env: dict[str, str], timeout: float = 300) -> subprocess.CompletedProcess[str]:
    proc = subprocess.run(argv, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)
    assert proc.returncode == 0, f"{' '.join(argv)} failed:\n{proc.stdout}\n{proc.stderr}"
    return proc


@pytest.fixture(scope="module")
def fresh_venv(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict[str, str]]:
    tmp = tmp_path_factory.mktemp("wheel")
    env = {k: v for k, v in os.environ.items() if k not in ("WMR_ROOT", "PYTHONPATH")}
    _run([sys.executable, "-m", "pip", "wheel", str(ROOT), "--no-deps", "--no-build-isolation", "-q",
          "-w", str(tmp / "dist")], tmp, env)
    wheels = list((tmp / "dist").glob("wmrfil-*.whl"))
    assert len(wheels) == 1
    venv = tmp / "venv"
    _run([sys.executable, "-m", "venv", "--without-pip", str(venv)], tmp, env)
    site = Path(_run([str(venv / "bin" / "python"), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                     tmp, env).stdout.strip())
    # the dependencies (numpy, torch, onnx, ...) from the project venv; wmrfil itself from the wheel
    (site / "deps.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    _run([sys.executable, "-m", "pip", "--python", str(venv / "bin" / "python"), "install", "--no-deps",
          "--no-index", "-q", str(wheels[0])], tmp, env)
    work = tmp / "elsewhere"  # not the checkout: nothing may be found relative to the working directory
    work.mkdir()
    return venv, env | {"HOME": str(tmp)}


def test_the_installed_package_uses_its_own_copy_of_the_project_files(fresh_venv) -> None:
    venv, env = fresh_venv
    proc = _run([str(venv / "bin" / "python"), "-c",
                 "import wmrfil, wmrfil.resources as r; print(wmrfil.__file__); print(r.project_root()); "
                 "print(r.model_path().is_file(), (r.firmware_dir() / 'generated' / 'gain_mlp.h').is_file())"],
                venv.parent / "elsewhere", env)
    package_file, root, found = proc.stdout.splitlines()
    assert package_file.startswith(str(venv)) and root.startswith(str(venv)) and root.endswith("_project")
    assert found == "True True"


def test_installed_host_tool_runs_sim_and_a_python_twin_track(fresh_venv) -> None:
    venv, env = fresh_venv
    work, tool = venv.parent / "elsewhere", str(venv / "bin" / "host-tool")
    sim = _run([tool, "sim", "circle", "--controller", "proposed", "--duration", "3", "--json"], work, env)
    row = json.loads(sim.stdout)[0]
    assert row["controller"] == "proposed" and 0 < row["iae"] < 10
    track = _run([tool, "track", "circle", "--emulator", "python", "--duration", "3", "--json", "--quiet"], work, env)
    row = json.loads(track.stdout)[0]
    assert row["target"] == "emulated-python" and row["steps"] == 30 and row["final_error_m"] < 0.5
    assert _run([tool, "--version"], work, env).stdout.startswith("host-tool (wmrfil) ")
