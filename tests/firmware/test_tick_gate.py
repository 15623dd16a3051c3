"""The tick gate (make tick-check): the 10 Hz control tick's instruction count under QEMU -icount
shift=0 is deterministic, so it is gated like the image size; a lowered budget fails the build.
And the gain kernel is one computation on the native build (portable C), the STM32 image
(SMLAD/SMLAW and LDM blocks) and the Python twin (learn/gain_kernel.py): the same gains' bits."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import numpy as np
import pytest

from wmrfil.learn import export as ex

from .fwbuild import require_tool, run_make

TICK = re.compile(r"^TICK instructions_max=(\d+) instructions_mean=(\d+) tick_limit=(\d+)$", re.M)
HASH = re.compile(r"nn_hash=(\d+)")
NN_HASH_INPUTS = 2000  # app/tickbench/tickbench_app.c


@pytest.fixture(scope="module")
def build(tmp_path_factory: pytest.TempPathFactory) -> Path:
    require_tool("arm-none-eabi-gcc")
    require_tool("qemu-system-arm")
    return tmp_path_factory.mktemp("tickgate")


def tick_check(build: Path, *settings: str) -> subprocess.CompletedProcess[str]:
    return run_make("tick-check", f"BUILD={build}", *settings, timeout=600)


def test_tick_is_within_the_budget_and_the_gate_fails_over_a_lowered_one(build: Path) -> None:
    ok = tick_check(build)
    assert ok.returncode == 0, ok.stdout + ok.stderr
    m = TICK.search(ok.stdout)
    assert m, ok.stdout
    worst, mean, limit = map(int, m.groups())
    assert limit == 8000  # issue 14's budget is the build's gate (firmware/config.mk TICK_LIMIT)
    assert 1000 < mean <= worst <= limit  # the real tick ran (the MLP alone is thousands)
    again = tick_check(build)  # deterministic: the same count on a second run
    m_again = TICK.search(again.stdout)
    assert m_again and m_again.groups() == m.groups(), again.stdout + again.stderr
    over = tick_check(build, f"TICK_LIMIT={worst - 1}")
    assert over.returncode != 0
    assert f"error: control tick {worst} instructions exceeds the {worst - 1}-instruction limit" in over.stdout


def test_the_100_hz_build_keeps_the_tick_within_the_budget(build: Path) -> None:
    """The fast CONTROL_RATE_HZ (issue 14's 100 Hz option): the same gate over the 90 s circles, now
    ten times the control ticks (45,000), each within the 8,000-instruction budget."""
    from wmrfil.control_clock import ControlClock
    from wmrfil.protocol.messages import CONTROL_RATES_HZ
    fast = ControlClock.of_rate(max(CONTROL_RATES_HZ))
    run = tick_check(build, *fast.make_setting, f"PD_RATE_HZ={fast.rate_hz}")
    assert run.returncode == 0, run.stdout + run.stderr
    m = TICK.search(run.stdout)
    assert m, run.stdout
    worst, mean, limit = map(int, m.groups())
    assert 1000 < mean <= worst <= limit
    assert f"over {90 * 5 * fast.rate_hz} ticks" in run.stdout, run.stdout


def twin_hash(network: object = None) -> int:
    """tickbench's nn_hash from the Python twin (the committed network, or `network`): the same
    LCG inputs, FNV-1a over the gains' bits."""
    lcg, values = 12345, []
    for _ in range(NN_HASH_INPUTS * 6):
        lcg = (lcg * 1664525 + 1013904223) & 0xFFFFFFFF
        values.append((lcg >> 16) - 32768)
    x = np.array(values, dtype=np.float64).reshape(-1, 6) / np.array([1024, 1024, 8192, 1024, 1024, 8192])
    model = network if network is not None else ex.firmware_gain_model()
    gains = model.forward(x).astype(np.float32)  # type: ignore[attr-defined]
    h = 2166136261
    for byte in gains.tobytes():  # little-endian float32s in order, as the C hashes them
        h = ((h ^ byte) * 16777619) & 0xFFFFFFFF
    return h


def test_native_stm32_and_twin_kernels_give_the_same_gains(build: Path) -> None:
    arm = tick_check(build, "TICK_LIMIT=1000000")
    assert arm.returncode == 0, arm.stdout + arm.stderr
    native = run_make("native", "APP=tickbench", f"BUILD={build}")
    assert native.returncode == 0, native.stdout + native.stderr
    out = subprocess.run([str(build / "native-tickbench" / "wmr-native")], input=b"", capture_output=True,
                         timeout=120).stdout.decode()
    arm_hash, native_hash = (int(HASH.search(t).group(1)) for t in (arm.stdout, out))  # type: ignore[union-attr]
    assert arm_hash == native_hash == twin_hash()
    # and the image did use the DSP kernel (SMLAD), the native one the portable C
    dis = subprocess.run(["arm-none-eabi-objdump", "-d", str(build / "stm32f4-hil-tickbench" / "wmr.elf")],
                         capture_output=True, text=True, check=True).stdout
    assert "smlad" in dis and "smlawb" in dis and "ssat" in dis


def test_stack_gate_reports_a_worst_case_within_the_reservation(build: Path) -> None:
    """make stm32f4 follows the -fstack-usage frames along the call graph (tools/stack_depth.py):
    the control app's deepest chain runs through the link poll and the frame encoder, with the
    frames of the link-time optimised code (LTO: the link step's .su file) counted, not 0."""
    out = run_make("stm32f4", f"BUILD={build}")
    assert out.returncode == 0, out.stdout + out.stderr
    m = re.search(r"^STACK worst=(\d+) reserved=(\d+) margin=(-?\d+)$", out.stdout, re.M)
    assert m, out.stdout
    worst, reserved, margin = map(int, m.groups())
    assert 1000 < worst <= reserved and margin == reserved - worst
    assert re.search(r"deepest chain .*app_main\S* [1-9]\d* -> poll_link\S* [1-9]\d* .*port_send [1-9]\d* "
                     r".*wmr_frame_encode", out.stdout), out.stdout


@pytest.mark.parametrize("robot", ["table2", "mini", "cart"])
def test_the_improved_controller_builds_keep_the_tick_budget(build: Path, robot: str) -> None:
    """`host-tool track` runs `proposed`, the improved controller: the firmware built with the
    robot's own network, law hedge, dead zone and exact feed-forward (fil/controller_build.py).
    Those builds ship as the default on each emulated robot, so they keep TICK_LIMIT (8,000) too,
    and the Python twin of their network gives the image's gains, bit for bit."""
    from wmrfil.fil.controller_build import firmware_build
    from wmrfil.robots import load_robot

    fb = firmware_build("proposed", load_robot(robot))
    assert fb.header_dir is not None
    out = tick_check(build / robot, f"GAIN_HEADER_DIR={fb.header_dir}")
    assert out.returncode == 0, out.stdout + out.stderr  # the gate: max <= TICK_LIMIT
    m = TICK.search(out.stdout)
    assert m, out.stdout
    worst, _, limit = map(int, m.groups())
    print(f"\n[tick gate] the improved {robot} build: max {worst} instructions")
    assert 1000 < worst <= limit == 8000
    network, _ = fb.twin_controller()
    assert int(HASH.search(out.stdout).group(1)) == twin_hash(network)  # type: ignore[union-attr]
