"""Board files (firmware/boards/*.toml): the generated headers are fresh, a description that breaks
a rule of the part is refused with one line, and every board builds within the size budget."""
from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
BOARDGEN = REPO / "tools" / "boardgen.py"
BOARDS = sorted(p.stem for p in (REPO / "firmware" / "boards").glob("*.toml"))


def boardgen(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, str(BOARDGEN), *args], capture_output=True, text=True)


def test_generated_board_headers_are_fresh(tmp_path: Path) -> None:
    assert boardgen("--out", str(tmp_path)).returncode == 0
    for board in BOARDS:
        rel = f"firmware/targets/stm32f4/boards/{board}/board.h"
        assert (tmp_path / rel).read_text() == (REPO / rel).read_text(), f"stale {rel}: run python3 tools/boardgen.py"
    assert boardgen("--check").returncode == 0


def test_check_mode_detects_a_hand_edit(tmp_path: Path) -> None:
    assert boardgen("--out", str(tmp_path)).returncode == 0
    victim = tmp_path / "firmware/targets/stm32f4/boards/wmr_f405/board.h"
    victim.write_text(victim.read_text().replace("#define BOARD_PWM_HZ 20000u", "#define BOARD_PWM_HZ 25000u"))
    result = boardgen("--out", str(tmp_path), "--check")
    assert result.returncode == 1 and "wmr_f405/board.h" in result.stderr


@pytest.mark.parametrize("old, new, message", [
    ('pwm = "PB0", channel = 3', 'pwm = "PB0", channel = 4', "cannot carry TIM3_CH4"),
    ('pll_n = 336', 'pll_n = 400', "more than the 168000000 Hz"),
    ('flash_wait_states = 5', 'flash_wait_states = 4', "too few for HCLK 168000000 Hz"),
    ('timer = "TIM5"', 'timer = "TIM3"', "not a 32-bit timer"),
    ('standby = "PB8"', 'standby = "PB12"', "PB12 is already left motor IN1"),
    ('pwm_hz = 20_000', 'pwm_hz = 22_000', "must divide the 84000000 Hz timer clock"),
    ('usart = "USART1"', 'usart = "USART3"', "puts the link on USART1"),
])
def test_a_broken_board_file_is_refused_in_one_line(tmp_path: Path, old: str, new: str, message: str) -> None:
    text = (REPO / "firmware/boards/wmr_f405.toml").read_text()
    assert old in text
    (tmp_path / "boards").mkdir()
    (tmp_path / "boards" / "wmr_f405.toml").write_text(text.replace(old, new, 1))
    result = boardgen("--boards", str(tmp_path / "boards"), "--out", str(tmp_path))
    assert result.returncode == 2 and message in result.stderr, result.stderr
    assert len(result.stderr.strip().splitlines()) == 1


@pytest.mark.parametrize("board", BOARDS)
def test_each_board_builds_within_the_size_budget(board: str) -> None:
    proc = subprocess.run(["make", "-C", str(REPO / "firmware"), "--no-print-directory", "stm32f4", f"BOARD={board}"],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout[-1500:] + proc.stderr[-1500:]
    m = re.search(r"SIZE flash=(\d+) ram=(\d+) flash_limit=(\d+) ram_limit=(\d+)", proc.stdout)
    assert m, proc.stdout[-500:]
    flash, ram, flash_limit, ram_limit = map(int, m.groups())
    assert 0 < flash <= flash_limit and 0 < ram <= ram_limit


def test_an_unknown_board_is_refused() -> None:
    proc = subprocess.run(["make", "-C", str(REPO / "firmware"), "--no-print-directory", "stm32f4", "BOARD=nope"],
                          capture_output=True, text=True)
    assert proc.returncode != 0 and "unknown BOARD 'nope'" in proc.stderr
