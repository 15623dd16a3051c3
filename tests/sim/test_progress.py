"""The one progress display: redrawn in place on a terminal, plain lines elsewhere (a log, CI)."""
from __future__ import annotations

import io

from wmrfil.progress import ProgressDisplay


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_a_terminal_gets_one_redrawn_line_and_close_ends_it() -> None:
    out = _Terminal()
    display = ProgressDisplay(out)
    display.status("u 0.10 w 0.00")
    display.status("u 0.20 w 0.00")
    assert out.getvalue() == "\ru 0.10 w 0.00\033[K\ru 0.20 w 0.00\033[K"
    display.close()
    assert out.getvalue().endswith("\n")
    display.close()  # nothing left open: no second newline
    assert out.getvalue().count("\n") == 1


def test_elsewhere_each_status_is_a_line_and_bars_come_by_tenths() -> None:
    out = io.StringIO()
    display = ProgressDisplay(out)
    display.status("u 0.10 w 0.00")
    for done in range(101):
        display("train", done, 100)
    lines = out.getvalue().splitlines()
    assert lines[0] == "u 0.10 w 0.00" and "\r" not in out.getvalue()
    assert len(lines) == 1 + 11  # deciles 0..9 and the finished bar


def test_disabled_prints_nothing() -> None:
    out = _Terminal()
    display = ProgressDisplay(out, enabled=False)
    display.status("x")
    display("train", 1, 2)
    display.close()
    assert out.getvalue() == ""
