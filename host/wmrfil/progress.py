"""The one progress display of host-tool (train, track, ...): a line on stderr, redrawn in place
on a terminal; elsewhere (a log, a pipe, CI) one line per tenth of each stage, so logs stay short."""
from __future__ import annotations

import sys
import time
from typing import TextIO


class ProgressDisplay:
    """`display(stage, done, total, note)` draws a bar for `stage`; `display.show(stage, fraction,
    text)` draws free text (the live state of a track); `display.status(text)` a line with no end
    (teleop's state); `close()` ends a redrawn line."""

    def __init__(self, stream: TextIO | None = None, width: int = 30, enabled: bool = True) -> None:
        self.stream = stream or sys.stderr
        self.width, self.enabled = width, enabled
        self._tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self._last_decile: dict[str, int] = {}
        self._open_line = False
        self._start = time.monotonic()

    def __call__(self, stage: str, done: int, total: int, note: str = "") -> None:
        if total <= 0:
            return
        frac = min(max(done / total, 0.0), 1.0)
        self.show(stage, frac, f"{done}/{total}  {time.monotonic() - self._start:6.1f}s {note}")

    def show(self, stage: str, fraction: float, text: str) -> None:
        if not self.enabled:
            return
        frac = min(max(fraction, 0.0), 1.0)
        decile = int(frac * 10)
        if not self._tty and self._last_decile.get(stage, -1) == decile and frac < 1.0:
            return
        self._last_decile[stage] = decile
        filled = int(round(frac * self.width))
        self._write(f"{stage:>8} [{'#' * filled}{'.' * (self.width - filled)}] {100 * frac:5.1f}% {text}",
                    keep_open=frac < 1.0)

    def status(self, text: str) -> None:
        """A status line with no progress: redrawn in place on a terminal, one line each elsewhere."""
        if self.enabled:
            self._write(text, keep_open=True)

    def _write(self, line: str, keep_open: bool) -> None:
        """On a terminal, `line` over the last one (left open for the next, unless finished);
        elsewhere a line of its own."""
        if self._tty:
            self.stream.write("\r" + line + "\033[K" + ("" if keep_open else "\n"))
            self._open_line = keep_open
        else:
            self.stream.write(line + "\n")
        self.stream.flush()

    def close(self) -> None:
        """End a line left open on a terminal (an interrupted stage)."""
        if self._open_line:
            self.stream.write("\n")
            self.stream.flush()
            self._open_line = False
