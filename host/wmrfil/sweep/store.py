"""The results file: CSV, one row per run keyed by the run's parameters, appended batch by batch as
results arrive (one write and an fsync per batch), so a killed sweep leaves every finished batch
on disk and at most a torn last line, which reopening cuts off."""
from __future__ import annotations

import csv
import io
import os
from pathlib import Path
from typing import Iterable

from ..errors import InputError
from .runs import KEY_FIELDS


class ResultsFileError(InputError):
    """A results file that belongs to another spec or cannot be read."""


class ResultsStore:
    def __init__(self, path: str | Path, fields: tuple[str, ...]) -> None:
        self.path, self.fields = Path(path), fields
        self.rows: dict[tuple[str, ...], dict[str, str]] = {}
        self._open()

    def _open(self) -> None:
        if not self.path.exists() or self.path.stat().st_size == 0:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self.path.write_text(",".join(self.fields) + "\n")
            return
        data = self.path.read_bytes()
        complete = data[:data.rfind(b"\n") + 1]  # a torn last line (the sweep was killed mid-write) is dropped
        try:
            lines = complete.decode().splitlines()
        except UnicodeDecodeError:
            raise ResultsFileError(f"{self.path}: not a sweep results file (not text)") from None
        header = next(csv.reader(lines[:1]), [])
        if tuple(header) != self.fields:
            raise ResultsFileError(f"{self.path}: its columns are not this spec's (another spec wrote it): "
                                   f"give another --out or delete it")
        good = len(lines[0].encode()) + 1
        for line, values in zip(lines[1:], csv.reader(lines[1:])):
            if len(values) != len(self.fields):
                break  # a torn line inside: keep what came before it
            row = dict(zip(self.fields, values))
            self.rows.setdefault(self.key(row), row)
            good += len(line.encode()) + 1
        if good < len(data):
            with open(self.path, "r+b") as f:
                f.truncate(good)

    @staticmethod
    def key(row: dict[str, str]) -> tuple[str, ...]:
        return tuple(row[k] for k in KEY_FIELDS)

    def has(self, key: tuple[object, ...]) -> bool:
        return key in self.rows

    def append(self, rows: Iterable[dict[str, str]]) -> int:
        """Write the rows not already stored; returns how many were written."""
        new = [r for r in rows if self.key(r) not in self.rows]
        if not new:
            return 0
        buf = io.StringIO()
        writer = csv.DictWriter(buf, self.fields, lineterminator="\n")
        writer.writerows(new)
        with open(self.path, "a") as f:
            f.write(buf.getvalue())
            f.flush()
            os.fsync(f.fileno())
        for r in new:
            self.rows[self.key(r)] = r
        return len(new)
