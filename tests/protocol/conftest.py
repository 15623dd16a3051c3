"""Fixtures for the protocol tests: the C driver (built under ASan/UBSan) and the vectors."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Iterator

import pytest
from proto_helpers import VECTORS, CDriver, make


@pytest.fixture(scope="session")
def c_build(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("proto_build")


@pytest.fixture(scope="session")
def c_driver(c_build: Path) -> Iterator[CDriver]:
    make("driver", c_build)
    driver = CDriver(c_build / "proto_driver")
    yield driver
    driver.close()


@pytest.fixture(scope="session")
def frame_vectors() -> list[dict[str, Any]]:
    return json.loads((VECTORS / "frames.json").read_text())["vectors"]


@pytest.fixture(scope="session")
def stream_vectors() -> list[dict[str, Any]]:
    return json.loads((VECTORS / "streams.json").read_text())["vectors"]


@pytest.fixture(scope="session")
def cobs_vectors() -> list[dict[str, Any]]:
    return json.loads((VECTORS / "cobs.json").read_text())["vectors"]
