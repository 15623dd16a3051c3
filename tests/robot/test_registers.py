"""Register-level checks of the STM32F4 drivers under QEMU (issue 17): the control image (HIL off)
runs on netduinoplus2 with `-d unimp,guest_errors` and QEMU's MMIO trace; the host drives it over
USART1 (PARAM_SETs that make the firmware store its parameters in flash, then a teleop command);
the modelled PWM timer is read back through the monitor. Every check is held against the board
file and RM0090 (register_checks.py), for each board; a deliberately broken copy of the drivers
fails every check."""
from __future__ import annotations

import shutil
import subprocess
import time
from dataclasses import dataclass
from pathlib import Path

import pytest
import register_checks as rc
from qemu_board import Access, QemuBoard

from wmrfil.link import Link
from wmrfil.params import get_param, set_param
from wmrfil.protocol.messages import Telemetry, VelocityCmd

REPO = Path(__file__).resolve().parents[2]
FIRMWARE = REPO / "firmware"
BOARDS = sorted(p.stem for p in (FIRMWARE / "boards").glob("*.toml"))
V_CMD, W_CMD = 0.21, 0.37  # m/s, rad/s: duties 0.077 / 0.133, away from a half count
KNOWN_GUEST_ERRORS = ("unassigned area of PPB: offset 0x42008",)  # DBGMCU_APB1_FZ: QEMU has no DBGMCU


def build(board: str, src: Path = FIRMWARE, flash_on_emulator: bool = False) -> Path:
    settings = [f"BOARD={board}"]
    if flash_on_emulator:
        settings += ["BUILD=build/regcheck", "OPT_STM32=-O2 -DWMR_FLASH_PARAMS_ON_EMULATOR=1"]
    proc = subprocess.run(["make", "-C", str(src), "--no-print-directory", "stm32f4", *settings],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    dirs = subprocess.run(["make", "-C", str(src), "--no-print-directory", "print-dirs", *settings],
                          capture_output=True, text=True, check=True).stdout
    return src / dict(f.split("=", 1) for f in dirs.split())["STM32_DIR"] / "wmr.elf"


@dataclass
class Run:
    trace: list[Access]
    guest_errors: list[str]
    duty: tuple[float, float] | None
    readback: dict[int, int]


def run_board(elf: Path, b: dict, workdir: Path, drive: bool) -> Run:
    qemu = QemuBoard(elf, workdir, trace=True)
    duty = None
    try:
        with Link(qemu.link_path) as link:
            link.handshake()
            if drive:
                for name in ("pd_kp", "pd_kd", "du_max", "dw_max"):  # duty = kff * wheel speed target
                    set_param(link, name, 0.0)
                kff, r, d = (get_param(link, n).value for n in ("pd_kff", "wheel_radius", "track"))
                # the firmware stores the table once settled (0.5 s) and at rest: wait for the
                # write's end (the data cache reset, its last step)
                qemu.wait_for_log("addr 0x40023c00 value 0x1000 ")
                telemetry: list[Telemetry] = []
                for _ in range(12):
                    link.send(VelocityCmd(u=V_CMD, w=W_CMD))
                    end = time.monotonic() + 0.1
                    while time.monotonic() < end:
                        telemetry += [m for m in link.messages(0.01) if isinstance(m, Telemetry)]
                last = telemetry[-1]
                assert last.mode == 1 and abs(last.u_cmd - V_CMD) < 1e-6 and abs(last.w_cmd - W_CMD) < 1e-6
                duty = (kff * (last.u_cmd - last.w_cmd * d / 2) / r, kff * (last.u_cmd + last.w_cmd * d / 2) / r)
            else:  # a few control ticks (the left PWM compare written each tick)
                md = b["motor_driver"]
                ccr = rc.TIMERS[md["pwm_timer"]] + 0x34 + 4 * (md["left"]["channel"] - 1)
                qemu.wait_for_log(f"addr 0x{ccr:08x} value", 8)
        qemu.monitor("stop")
        pwm = rc.TIMERS[b["motor_driver"]["pwm_timer"]]
        readback = {a: qemu.read_word(a) for a in (pwm + 0x28, pwm + 0x2C, pwm + 0x3C, pwm + 0x40, pwm + 0x1C)}
        for side in ("left", "right"):
            tim = rc.TIMERS[b["encoders"][side]["timer"]]
            readback.update({a: qemu.read_word(a) for a in (tim + 0x08, tim + 0x18, tim + 0x20)})
        qemu.monitor("quit")  # flushes the log
        qemu.proc.wait(timeout=10)
    finally:
        qemu.close()
    return Run(qemu.accesses(), qemu.guest_errors(), duty, readback)


def all_problems(run: Run, b: dict, drive: bool) -> dict[str, list[str]]:
    md = b["motor_driver"]
    tick = rc.TIMERS[md["pwm_timer"]] + 0x34 + 4 * (md["left"]["channel"] - 1)
    out = {
        "clocks": rc.check_clocks_before_access(run.trace),
        "pins": rc.check_pins(run.trace, b),
        "pwm": rc.check_pwm(run.trace, b, run.duty),
        "encoders": rc.check_encoders(run.trace, b),
        "watchdog": rc.check_watchdog(run.trace, b, tick),
        "reset_cause": rc.check_reset_cause(run.trace),
        "clock_tree": rc.check_clock_tree_on_emulator(run.trace),
    }
    if drive:
        assert run.duty is not None
        out["direction"] = rc.check_direction(run.trace, b, run.duty)
        out["flash_params"] = rc.check_flash_params(run.trace, b)
    return out


@pytest.fixture(scope="module")
def f405_run(tmp_path_factory: pytest.TempPathFactory) -> Run:
    elf = build("wmr_f405", flash_on_emulator=True)
    return run_board(elf, rc.board(FIRMWARE / "boards" / "wmr_f405.toml"), tmp_path_factory.mktemp("f405"), True)


def test_f405_drivers_match_the_board_file(f405_run: Run) -> None:
    b = rc.board(FIRMWARE / "boards" / "wmr_f405.toml")
    problems = all_problems(f405_run, b, drive=True)
    assert not any(problems.values()), problems
    assert all(any(k in e for k in KNOWN_GUEST_ERRORS) for e in f405_run.guest_errors), f405_run.guest_errors


def test_f405_hand_computed_registers(f405_run: Run) -> None:
    """The same facts as numbers worked out by hand from RM0090 and the board file."""
    t, rb = f405_run.trace, f405_run.readback
    # GPIOB: PB0/PB1 AF (10), PB3 AF, PB8 and PB12-15 outputs (01); AFRL PB0 AF2, PB1 AF2, PB3 AF1
    assert rc.last_write(t, 0x4002_0400) == 0x5501_008A
    assert rc.last_write(t, 0x4002_0420) == 0x0000_1022
    # GPIOA: PA0-3 AF, PA9/PA10 AF, PA15 AF; pull-ups on PA0, PA1, PA3 (RX), PA10 (RX), PA15
    assert rc.last_write(t, 0x4002_0000) == 0x8028_00AA
    assert rc.last_write(t, 0x4002_000C) == 0x4010_0045
    # TIM3 at 84 MHz: 20 kHz is 4200 counts (ARR 4199, PSC 0), held by the modelled timer
    assert (rb[0x4000_0428], rb[0x4000_042C]) == (0, 4199)
    # duty 0.025 * (0.21 -+ 0.37 * 0.15) / 0.05 = 0.07725 / 0.13275 -> 324.45 / 557.55 counts
    assert (rb[0x4000_043C], rb[0x4000_0440]) == (324, 558)
    # encoders: SMCR encoder mode 3, CCER: left 0, right CC1P (reversed)
    assert (rb[0x4000_0008], rb[0x4000_0C08], rb[0x4000_0020], rb[0x4000_0C20]) == (3, 3, 0, 2)
    # IWDG 500 ms at 32 kHz / 4: RLR 4000
    assert rc.writes(t, 0x4000_3004)[0] == 0 and rc.writes(t, 0x4000_3008)[0] == 4000


def test_readback_equals_what_was_written(f405_run: Run) -> None:
    for addr, value in f405_run.readback.items():
        assert rc.last_write(f405_run.trace, addr) == value, hex(addr)


@pytest.mark.parametrize("board", [b for b in BOARDS if b != "wmr_f405"])
def test_other_boards_boot_as_their_board_file_says(board: str, tmp_path: Path) -> None:
    b = rc.board(FIRMWARE / "boards" / f"{board}.toml")
    run = run_board(build(board), b, tmp_path, drive=False)
    problems = all_problems(run, b, drive=False)
    assert not any(problems.values()), problems


BREAKS = {  # file -> (good text, broken text): one deliberate driver bug per check
    "targets/stm32f4/motors.c": [
        ("    RCC_APB1ENR |= BOARD_APB1ENR_TIMERS; /* the PWM and both encoder timers */\n", ""),
        ("    encoder_timer_init(BOARD_ENC_RIGHT_TIMER, BOARD_ENC_RIGHT_REVERSED != 0);\n",
         "    encoder_timer_init(BOARD_ENC_RIGHT_TIMER, BOARD_ENC_RIGHT_REVERSED != 0);\n"
         "    RCC_APB1ENR |= BOARD_APB1ENR_TIMERS;\n"),
        ("TIM_ARR(tim) = pwm_period_counts - 1u;", "TIM_ARR(tim) = pwm_period_counts;"),
        ("reversed ? TIM_CCER_CC1P : 0u", "reversed ? (1u << 3) : 0u"),  # CC1NP, not CC1P
        ("gpio_write(in1_gpio, in1_pin, duty > 0.0f);", "gpio_write(in1_gpio, in1_pin, duty < 0.0f);"),
    ],
    "targets/stm32f4/gpio.c": [("        replace_fields(&GPIO_PUPDR(p->base), p->moder_mask, p->pupdr);\n", "")],
    "targets/stm32f4/watchdog.c": [
        ("    IWDG_KR = IWDG_KEY_RELOAD;\n}\n\nvoid iwdg_stretch", "}\n\nvoid iwdg_stretch"),
        ("    RCC_CSR |= RCC_CSR_RMVF;", ""),
    ],
    "targets/stm32f4/flash_params.c": [("    FLASH_CR = FLASH_CR_LOCK;", "    FLASH_CR = FLASH_CR_PSIZE_X32;")],
    "targets/stm32f4/hal_stm32.c": [("    RCC_AHB1ENR |= BOARD_AHB1ENR_GPIO;\n    motors_preset_pins();\n",
                                     "    motors_preset_pins();\n    RCC_AHB1ENR |= BOARD_AHB1ENR_GPIO;\n")],
    "targets/stm32f4/clock.c": [("    RCC_CR |= RCC_CR_HSION;\n", "")],
}


def test_broken_drivers_fail_every_check(tmp_path: Path) -> None:
    src = tmp_path / "firmware"
    shutil.copytree(FIRMWARE, src, ignore=shutil.ignore_patterns("build"))
    for rel, edits in BREAKS.items():
        path = src / rel
        text = path.read_text()
        for good, bad in edits:
            assert good in text, f"{rel}: the driver changed, update the break: {good!r}"
            text = text.replace(good, bad, 1)
        path.write_text(text)
    b = rc.board(FIRMWARE / "boards" / "wmr_f405.toml")
    run = run_board(build("wmr_f405", src, flash_on_emulator=True), b, tmp_path, drive=True)
    problems = all_problems(run, b, drive=True)
    assert all(problems.values()), {k: v for k, v in problems.items() if not v}
