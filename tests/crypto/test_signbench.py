"""The verification cost under QEMU -icount (deterministic instruction counts, so they may be
gated) through the bench's own module: what `host-tool bench` reports."""
from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from wmrfil.bench.sign_cost import measure_signing

FIRMWARE = Path(__file__).resolve().parents[2] / "firmware"
CPU_HZ = 168e6


@pytest.fixture(scope="module")
def cost(tmp_path_factory: pytest.TempPathFactory):  # type: ignore[no-untyped-def]
    if shutil.which("qemu-system-arm") is None or shutil.which("arm-none-eabi-gcc") is None:
        pytest.fail("qemu-system-arm and arm-none-eabi-gcc are needed (tools/bootstrap installs them)")
    return measure_signing(FIRMWARE, tmp_path_factory.mktemp("signbench"))


def test_every_real_frame_accepted_every_forged_or_replayed_one_refused(cost) -> None:  # type: ignore[no-untyped-def]
    assert cost.accepted == 2 * cost.runs and cost.refused == 2 * cost.runs
    assert cost.checksums_agree  # native and STM32 computed the same tags


def test_verification_cost_per_frame(cost) -> None:  # type: ignore[no-untyped-def]
    ins = cost.instructions
    # measured 5,149 (VELOCITY_CMD) and 18,714 (REF_POSES): one BLAKE2s block, then four
    assert 4_000 < ins["verify_cmd"] <= 5_500
    assert 3.2 * ins["verify_cmd"] < ins["verify_ref"] <= 20_000
    # a forged frame costs what a real one does (the tag is always computed and compared whole)
    assert abs(ins["forged_cmd"] - ins["verify_cmd"]) <= 0.02 * ins["verify_cmd"]
    # 10 Hz VELOCITY_CMD + 5 Hz HEARTBEAT signed: far under 1 % of the CPU
    assert 15 * ins["verify_cmd"] / CPU_HZ < 0.001


def test_mac_code_fits_the_flash_allowance(cost) -> None:  # type: ignore[no-untyped-def]
    assert 800 < cost.mac_flash <= 2048
