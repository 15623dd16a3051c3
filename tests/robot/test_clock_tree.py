"""What QEMU cannot show (its RCC and IWDG read 0), run on the host against a simulated RCC whose
ready flags follow the enable bits: the clock set-up with a crystal that starts, one that never
does, and a PLL that never locks either (docs/boards.md); the reset cause after a watchdog reset
and the watchdog's prescaler and reload (watchdog.c)."""
from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
SIM = Path(__file__).resolve().parent / "clock_sim"
PLL_HSE, PLL_HSI, HSI, EMULATED = 1, 2, 0, 3


@pytest.fixture(scope="module")
def clock_sim(tmp_path_factory: pytest.TempPathFactory):  # type: ignore[no-untyped-def]
    if shutil.which("gcc") is None:
        pytest.fail("gcc is not installed (tools/bootstrap installs it)")
    out = tmp_path_factory.mktemp("clock")

    def build(board: str) -> Path:
        exe = out / f"clock_sim_{board}"
        subprocess.run(["make", "-C", str(REPO / "firmware"), "--no-print-directory", "clock-sim", f"BOARD={board}",
                        f"SIM_DIR={SIM}", f"OUT={exe}"], check=True, capture_output=True, text=True)  # make knows the flags
        return exe

    def run(board: str, scenario: str, *args: str) -> dict[str, int]:
        text = subprocess.run([str(build(board)), scenario, *args], check=True, capture_output=True, text=True).stdout
        return {k: int(v, 0) for k, v in (line.split("=") for line in text.split())}
    return run


def test_crystal_starts_pll_from_hse(clock_sim) -> None:  # type: ignore[no-untyped-def]
    r = clock_sim("wmr_f405", "ok")
    assert r["source"] == PLL_HSE and r["sysclk"] == 168_000_000 and r["timer"] == 84_000_000
    # PLLCFGR: M 8, N 336 (bits 6-14), P 2 (bits 16-17 = 0), Q 7 (bits 24-27), source HSE (bit 22)
    assert r["pllcfgr"] == 8 | 336 << 6 | 7 << 24 | 1 << 22
    assert r["acr"] & 7 == 5 and r["cfgr"] & 3 == 2 and (r["cfgr"] >> 10 & 7, r["cfgr"] >> 13 & 7) == (5, 4)


def test_crystal_never_ready_runs_the_pll_from_hsi(clock_sim) -> None:  # type: ignore[no-untyped-def]
    r = clock_sim("wmr_f405", "no-crystal")
    assert r["source"] == PLL_HSI and r["sysclk"] == 168_000_000 and r["pclk1"] == 42_000_000
    assert r["pllcfgr"] == 16 | 336 << 6 | 7 << 24  # M 16: the same 1 MHz VCO input, source HSI
    assert not r["cr"] & 1 << 16  # HSE switched off again
    assert r["first_hseon"] > 0  # the crystal was tried; the wait on it ended (bounded): we got here


def test_no_crystal_and_no_pll_stays_on_hsi(clock_sim) -> None:  # type: ignore[no-untyped-def]
    r = clock_sim("wmr_f405", "no-crystal-no-pll")
    assert r["source"] == HSI and r["sysclk"] == r["pclk1"] == r["pclk2"] == 16_000_000
    assert r["cfgr"] & 3 == 0 and not r["cr"] & 1 << 24  # SW = HSI, PLL off


def test_emulator_stops_at_once(clock_sim) -> None:  # type: ignore[no-untyped-def]
    r = clock_sim("wmr_f405", "emulator")
    assert r["source"] == EMULATED and r["sysclk"] == 168_000_000 and r["pclk1"] == 42_000_000
    assert r["accesses"] <= 3 and r["first_hseon"] == -1


def test_other_boards_clock_trees(clock_sim) -> None:  # type: ignore[no-untyped-def]
    f411 = clock_sim("blackpill_f411", "ok")
    assert f411["sysclk"] == 84_000_000 and f411["pllcfgr"] == 25 | 336 << 6 | 1 << 16 | 7 << 24 | 1 << 22
    assert f411["acr"] & 7 == 2 and (f411["cfgr"] >> 10 & 7, f411["cfgr"] >> 13 & 7) == (4, 0)
    f446 = clock_sim("nucleo_f446re", "ok")
    assert f446["sysclk"] == 168_000_000 and 0 < f446["first_hsebyp"] < f446["first_hseon"]  # bypass first
    f446_off = clock_sim("nucleo_f446re", "no-crystal")
    assert f446_off["source"] == PLL_HSI and not f446_off["cr"] & (1 << 16 | 1 << 18)  # HSEON, HSEBYP off


def test_reset_cause_and_watchdog_setting(clock_sim) -> None:  # type: ignore[no-untyped-def]
    r = clock_sim("wmr_f405", "reset-by-watchdog", "500")
    assert r["watchdog_reset"] == 1 and r["csr"] & 1 << 24  # seen, then cleared with RMVF
    assert (r["pr"], r["rlr"], r["kr"]) == (0, 4000, 0xAAAA)  # 500 ms: 4000 counts of 32 kHz / 4
    assert clock_sim("wmr_f405", "reset-by-pin", "500")["watchdog_reset"] == 0
    # 2 s asked, but the board file's 500 ms is shorter: the board wins
    longer = clock_sim("wmr_f405", "reset-by-pin", "2000")
    assert (longer["pr"], longer["rlr"]) == (0, 4000)
    # 300 ms (shorter than the board's): PR 0, RLR 300 * 32 / 4 = 2400
    assert clock_sim("wmr_f405", "reset-by-pin", "300")["rlr"] == 2400
