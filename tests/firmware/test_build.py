"""The firmware builds: unit tests under sanitizers, the STM32 image and its size, cppcheck, native."""

from __future__ import annotations

import re
import subprocess

import pytest

from .fwbuild import FIRMWARE, build_dirs, make_ok, require_tool, run_make

SIZE_LINE = re.compile(r"^SIZE flash=(\d+) ram=(\d+) flash_limit=(\d+) ram_limit=(\d+)$", re.M)


def stm32_sizes(output: str) -> tuple[int, int]:
    match = SIZE_LINE.search(output)
    assert match, f"no SIZE line in the make output:\n{output}"
    flash, ram, flash_limit, ram_limit = map(int, match.groups())
    # 28 KB flash and 8 KB RAM: the control app, signed link included (issue 14); 64 KB and 20 KB:
    # bring-up apps
    assert (flash_limit, ram_limit) in ((28 * 1024, 8 * 1024), (64 * 1024, 20 * 1024))
    return flash, ram


def test_core_unit_tests_pass_under_asan_ubsan() -> None:
    out = make_ok("test")
    match = re.search(r"core unit tests: (\d+) checks, (\d+) failed", out)
    assert match, out
    checks, failed = map(int, match.groups())
    assert failed == 0
    assert checks >= 150, "the unit tests lost checks"
    for suite in ("kinematic", "limiter", "expiry", "wheels", "odometry", "paths", "ring", "text"):
        assert re.search(rf"^{suite}\s+\d+ checks, 0 failed$", out, re.M), f"suite {suite} missing"
    assert "-fsanitize=address,undefined" in (FIRMWARE / "build" / "tests" / ".flags").read_text()
    # make test runs every C unit test: the control app's pieces and the codec's too
    assert re.search(r"app unit tests: (\d+) checks, 0 failed", out)
    assert re.search(r"wmr proto unit tests: [1-9]\d* checks, 0 failed", out)


def test_stm32_image_builds_and_fits() -> None:
    require_tool("arm-none-eabi-gcc")
    out = make_ok("stm32f4")  # the default application, whichever it is
    flash, ram = stm32_sizes(out)
    assert 0 < flash <= 64 * 1024
    assert 0 < ram <= 20 * 1024
    build = build_dirs()[1]
    for suffix in ("elf", "bin", "hex"):
        assert (build / f"wmr.{suffix}").stat().st_size > 0
    # The raw image is exactly what goes to flash: it must match the flash figure, up to the
    # padding before .text (aligned to its most-aligned input: newlib's strlen, 64 bytes).
    assert abs((build / "wmr.bin").stat().st_size - flash) < 64


@pytest.mark.parametrize(
    "settings", [["HIL=1"], ["PD_RATE_HZ=100"], ["HIL=1", "PD_RATE_HZ=100"], ["APP=echo"]]
)
def test_stm32_variants_build_and_fit(settings: list[str]) -> None:
    require_tool("arm-none-eabi-gcc")
    flash, ram = stm32_sizes(make_ok("stm32f4", *settings))
    assert flash <= 64 * 1024 and ram <= 20 * 1024


def test_bad_pd_rate_is_refused() -> None:
    proc = run_make("native", "PD_RATE_HZ=15")
    assert proc.returncode != 0
    assert "WMR_PD_RATE_HZ must be a multiple" in proc.stdout + proc.stderr


def test_cppcheck_clean() -> None:
    require_tool("cppcheck")
    make_ok("cppcheck")


@pytest.mark.parametrize("sanitize", [False, True])
def test_native_echoes_on_stdio(sanitize: bool) -> None:
    settings = ["APP=echo"] + (["SANITIZE=1"] if sanitize else [])
    make_ok("native", *settings)
    exe = build_dirs(*settings)[0] / "wmr-native"
    proc = subprocess.run(
        [str(exe), "--link", "stdio"], input=b"ping\x00\xff", capture_output=True, timeout=20
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith(b"wmr-fil echo firmware; native")
    assert proc.stdout.endswith(b"Hz\r\nping\x00\xff")


def test_native_rejects_bad_arguments() -> None:
    make_ok("native", "APP=echo")
    exe = build_dirs("APP=echo")[0] / "wmr-native"
    for args, message in (
        (["--bogus"], b"unknown option '--bogus'"),
        (["--link"], b"missing value for '--link'"),
        (["--link", "fd:987"], b"fd:987 is not an open file descriptor"),
        (["--hil", "tcp:1"], b"unknown port 'tcp:1'"),
    ):
        proc = subprocess.run([str(exe), *args], capture_output=True, timeout=10)
        assert proc.returncode == 2
        assert message in proc.stderr


def _size_rows(*settings: str) -> tuple[dict[str, tuple[int, int]], int, int]:
    flash, ram = stm32_sizes(make_ok("stm32f4", *settings))
    out = make_ok("size-report", *settings)  # non-zero when the modules miss the section sums
    rows = {
        m.group(1).strip(): (int(m.group(2)), int(m.group(3)))
        for m in re.finditer(r"^(.{32}) +(\d+) +(\d+)$", out, re.M)
    }
    assert rows["total"] == (flash, ram)
    assert sum(f for name, (f, _) in rows.items() if name != "total") == flash
    stack = re.search(r"^STACK_SIZE = (\d+);", (FIRMWARE / "targets/stm32f4/stm32f405.ld").read_text(), re.M)
    assert stack and rows["stack (reserved)"] == (0, int(stack.group(1)))
    assert rows["targets/stm32f4/usart"][1] >= 1536  # the four USART rings
    return rows, flash, ram


def test_size_report_by_module_adds_up() -> None:
    require_tool("arm-none-eabi-gcc")
    rows, _, _ = _size_rows("APP=echo", "LTO=0")  # one object per source file
    assert "core/ring" in rows and "app/echo" in rows


def test_size_report_names_the_sources_of_the_lto_image() -> None:
    """With LTO the code comes out of one link-time object: size_by_module.py gives each function
    and datum to its source file from the ELF's debug information."""
    require_tool("arm-none-eabi-gcc")
    rows, flash, _ = _size_rows("APP=control", "HIL=0")
    for module in ("app/control", "proto/wmr_messages", "crypto/wmr_blake2s", "core/wmr_trig",
                   "targets/stm32f4/startup", "gain-MLP weights"):
        assert rows[module][0] > 0, module
    assert not any(name.startswith("LTO (") or "ltrans" in name for name in rows)
    assert rows.get("LTO: strings, switch tables", (0, 0))[0] < 0.05 * flash


@pytest.mark.parametrize(
    "limit, message",
    [("FLASH_LIMIT=2048", "error: flash use"), ("RAM_LIMIT=2048", "error: RAM use")],
)
def test_size_gate_fails_the_build(limit: str, message: str) -> None:
    require_tool("arm-none-eabi-gcc")
    proc = run_make("stm32f4", "APP=echo", limit)  # the echo image: about 3.2 KB flash, 5 KB RAM
    assert proc.returncode != 0
    assert message in proc.stdout and "exceeds the 2048-byte limit" in proc.stdout


def test_the_image_links_only_its_own_direction_of_the_codec(tmp_path) -> None:  # type: ignore[no-untyped-def]
    """The firmware decodes what the host sends and encodes what it sends (the definition's
    directions): built without LTO, so every codec function that is linked keeps its symbol, no
    encoder of a host-to-firmware message and no decoder of a firmware-to-host one is in it."""
    from wmrfil.protocol import messages

    require_tool("arm-none-eabi-gcc")
    elf = tmp_path / "stm32f4" / "wmr.elf"
    make_ok("APP=control", "LTO=0", f"BUILD={tmp_path}", str(elf))
    names = subprocess.run(["arm-none-eabi-nm", str(elf)], capture_output=True, text=True, check=True).stdout
    linked = set(re.findall(r"\bwmr_(encode|decode)_(\w+)\b", names))
    never = {("encode" if cls.DIRECTION == "host_to_fw" else "decode", re.sub(r"(?<!^)(?=[A-Z])", "_", name).lower())
             for name, cls in ((c.__name__, c) for c in messages.MESSAGES.values())}
    assert linked and not linked & never, sorted(linked & never)
    # and the firmware does use both halves
    assert ("decode", "velocity_cmd") in linked and ("encode", "telemetry") in linked
