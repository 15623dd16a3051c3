"""Every file a user names is read through one check (input_limits.read_text_file): a FIFO, which
would hang the read, is refused in one line by the CSV path, the sweep spec and the identify log."""
from __future__ import annotations

import os
from pathlib import Path

import pytest

from wmrfil.errors import InputError
from wmrfil.identify.fit import read_identify_log
from wmrfil.sweep.spec import load_spec
from wmrfil.trajectories import CsvPath


@pytest.mark.parametrize("reader", [CsvPath.load, load_spec, read_identify_log])
def test_a_fifo_is_refused_not_read(tmp_path: Path, reader) -> None:
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    with pytest.raises(InputError, match="is a FIFO") as err:
        reader(fifo)
    assert "\n" not in str(err.value)


@pytest.mark.parametrize("reader", [CsvPath.load, load_spec, read_identify_log])
def test_a_missing_file_is_named(tmp_path: Path, reader) -> None:
    with pytest.raises(InputError, match="no such file"):
        reader(tmp_path / "nope")
