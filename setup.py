"""The wheel carries the project's files the package needs at run time (the committed model, the
robot files, the firmware sources, the protocol definition, the measuring scripts) under
wmrfil/_project, where wmrfil.resources finds them. Everything else is in pyproject.toml."""
from __future__ import annotations

import shutil
import sys
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

ROOT = Path(__file__).resolve().parent
sys.path.insert(0, str(ROOT / "host"))
from wmrfil.resources import BUNDLED, BUNDLED_PATHS  # noqa: E402

SKIP = shutil.ignore_patterns("build", "__pycache__", "*.pyc", "*.o", "*.d")


class BuildWithProjectFiles(build_py):
    def run(self) -> None:
        super().run()
        if getattr(self, "editable_mode", False):
            return  # an editable install runs from the checkout itself
        target = Path(self.build_lib) / "wmrfil" / BUNDLED
        shutil.rmtree(target, ignore_errors=True)
        for rel in BUNDLED_PATHS:
            src = ROOT / rel
            if src.is_dir():
                shutil.copytree(src, target / rel, ignore=SKIP)
            elif src.is_file():
                (target / rel).parent.mkdir(parents=True, exist_ok=True)
                shutil.copy2(src, target / rel)


setup(cmdclass={"build_py": BuildWithProjectFiles})
