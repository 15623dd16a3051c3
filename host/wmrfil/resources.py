"""Where the project's files are: the one place the package looks for the committed model, the
robot files, the firmware sources and the protocol definition.

A source checkout (editable install, `tools/bootstrap`) uses the checkout the package lives in; an
installed wheel carries a copy of those files under `wmrfil/_project` (setup.py's build step puts it
there); `WMR_ROOT` names another project folder. The root is found by its marker file, never by
counting parent directories.
"""
from __future__ import annotations

import os
from pathlib import Path

from .errors import WmrError

ROOT_ENV = "WMR_ROOT"
MARKER = Path("protocol") / "wmr.toml"  # the protocol definition: every project folder has one
BUNDLED = "_project"  # the folder inside the installed package that a wheel's copy lives in
# What a wheel carries (setup.py copies these; relative to the project root).
BUNDLED_PATHS = ("protocol/wmr.toml", "protocol/templates", "models", "firmware", "tools")  # robot files: package data


class ProjectFilesError(WmrError):
    """The project's files (model, firmware, protocol definition) are not where they should be."""


def _is_root(path: Path) -> bool:
    return (path / MARKER).is_file()


def project_root() -> Path:
    """$WMR_ROOT, else the checkout holding this package, else the copy an installed wheel carries."""
    override = os.environ.get(ROOT_ENV)
    if override:
        path = Path(override).expanduser().resolve()
        if not _is_root(path):
            raise ProjectFilesError(f"{ROOT_ENV}={override}: no {MARKER} there (it must name the project folder)")
        return path
    here = Path(__file__).resolve().parent
    bundled = here / BUNDLED
    if _is_root(bundled):
        return bundled
    for parent in here.parents:
        if _is_root(parent):
            return parent
    raise ProjectFilesError(f"the project's files ({MARKER}, models/, firmware/) are neither next to {here} "
                            f"nor in a wheel's copy; set {ROOT_ENV} to the project folder")


def project_path(*parts: str) -> Path:
    """A path under the project root (it need not exist)."""
    return project_root().joinpath(*parts)


def model_path() -> Path:
    """The committed gain model."""
    return project_path("models", "gain_mlp.onnx")


def firmware_dir() -> Path:
    """The firmware sources (the folder make runs in)."""
    path = project_path("firmware")
    if not (path / "Makefile").is_file():
        raise ProjectFilesError(f"firmware sources not found at {path} (set {ROOT_ENV} to the project folder)")
    return path


def generated_header(name: str) -> Path:
    """A header under firmware/generated/ (gain_mlp.h, mrac_constants.h)."""
    return firmware_dir() / "generated" / name
