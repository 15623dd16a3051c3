"""A plain-text progress bar on stderr (no dependency): redrawn in place on a terminal,
one line per tenth otherwise (logs stay short)."""
from __future__ import annotations

import sys
import time
from typing import TextIO


class ProgressBar:
    def __init__(self, stream: TextIO | None = None, width: int = 30, enabled: bool = True) -> None:
        self.stream = stream or sys.stderr
        self.width, self.enabled = width, enabled
        self._tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self._last_decile: dict[str, int] = {}
        self._start = time.monotonic()

    def __call__(self, stage: str, done: int, total: int, note: str = "") -> None:
        if not self.enabled or total <= 0:
            return
        frac = min(max(done / total, 0.0), 1.0)
        decile = int(frac * 10)
        if not self._tty and self._last_decile.get(stage, -1) == decile and done != total:
            return
        self._last_decile[stage] = decile
        filled = int(round(frac * self.width))
        line = (f"{stage:>8} [{'#' * filled}{'.' * (self.width - filled)}] {100 * frac:5.1f}% {done}/{total}"
                f"  {time.monotonic() - self._start:6.1f}s {note}")
        if self._tty:
            self.stream.write("\r" + line + ("\n" if done >= total else ""))
        else:
            self.stream.write(line + "\n")
        self.stream.flush()
