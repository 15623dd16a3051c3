#!/usr/bin/env python3
"""Generate each STM32F4 board's header from its description (standard library only).

    firmware/boards/<name>.toml  ->  firmware/targets/stm32f4/boards/<name>/board.h

The description says what is wired where (docs/boards.md); this script checks it against the
parts' limits and pin tables (RM0090 / RM0383 / RM0390 and the datasheets' alternate-function
tables) and works out everything the drivers need: the PLL and bus clocks, the alternate
function of every pin, each GPIO port's MODER/OTYPER/OSPEEDR/PUPDR/AFR fields, the RCC enable
bits, the IWDG prescaler and reload. A description that breaks a rule is refused with one line.

Usage:
  python3 tools/boardgen.py               regenerate every board's header in place
  python3 tools/boardgen.py --out DIR     write the tree under DIR (the staleness test does this)
  python3 tools/boardgen.py --check       exit 1 if a header differs from a fresh run
  python3 tools/boardgen.py --list        the board names
"""

from __future__ import annotations

import argparse
import re
import sys
import tomllib
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
BOARDS_DIR = ROOT / "firmware" / "boards"
HEADER_DIR = Path("firmware/targets/stm32f4/boards")


class BoardError(Exception):
    """A board description that cannot be built; the message names the file and the problem."""


# ---- the parts ------------------------------------------------------------------------------

@dataclass(frozen=True)
class Mcu:
    max_sysclk_hz: int
    max_pclk1_hz: int
    max_pclk2_hz: int
    ports: str  # GPIO ports the package has (the drivers enable ports A..C)
    wait_states_mhz: tuple[int, ...]  # HCLK limit (MHz) of 0, 1, 2, ... wait states at 2.7-3.6 V


MCUS = {
    # RM0090 table 10 (2.7-3.6 V: 30 MHz per wait state)
    "STM32F405": Mcu(168_000_000, 42_000_000, 84_000_000, "ABC", (30, 60, 90, 120, 150, 168)),
    # RM0383 table 6 (2.7-3.6 V); 84 MHz is the limit in the reset voltage scale 2
    "STM32F411": Mcu(84_000_000, 50_000_000, 100_000_000, "ABC", (30, 64, 90, 100)),
    # RM0390 table 5 (2.7-3.6 V); above 168 MHz needs over-drive, which this firmware does not set
    "STM32F446": Mcu(168_000_000, 45_000_000, 90_000_000, "ABC", (30, 60, 90, 120, 150, 180)),
}
HSI_HZ = 16_000_000
LSI_HZ = 32_000  # nominal; 17-47 kHz over temperature and parts (datasheet), see docs/boards.md

GPIO_BASE = {"A": 0x4002_0000, "B": 0x4002_0400, "C": 0x4002_0800}
AHB1ENR_GPIO_BIT = {"A": 0, "B": 1, "C": 2}
TIMERS = {"TIM2": (0x4000_0000, 0, 32), "TIM3": (0x4000_0400, 1, 16), "TIM4": (0x4000_0800, 2, 16),
          "TIM5": (0x4000_0C00, 3, 32)}  # base, APB1ENR bit, counter width
USARTS = {"link": "USART1", "hil": "USART2"}  # the USART driver's fixed assignment

# Alternate functions (datasheet "alternate function mapping", identical on F405/F411/F446 for
# these): (pin, signal) -> AF number.
ALTERNATE_FUNCTIONS = {
    ("PA9", "USART1_TX"): 7, ("PB6", "USART1_TX"): 7, ("PA10", "USART1_RX"): 7, ("PB7", "USART1_RX"): 7,
    ("PA2", "USART2_TX"): 7, ("PA3", "USART2_RX"): 7,
    ("PA0", "TIM2_CH1"): 1, ("PA5", "TIM2_CH1"): 1, ("PA15", "TIM2_CH1"): 1,
    ("PA1", "TIM2_CH2"): 1, ("PB3", "TIM2_CH2"): 1, ("PB10", "TIM2_CH3"): 1, ("PA2", "TIM2_CH3"): 1,
    ("PA3", "TIM2_CH4"): 1,
    ("PA6", "TIM3_CH1"): 2, ("PB4", "TIM3_CH1"): 2, ("PC6", "TIM3_CH1"): 2,
    ("PA7", "TIM3_CH2"): 2, ("PB5", "TIM3_CH2"): 2, ("PC7", "TIM3_CH2"): 2,
    ("PB0", "TIM3_CH3"): 2, ("PC8", "TIM3_CH3"): 2, ("PB1", "TIM3_CH4"): 2, ("PC9", "TIM3_CH4"): 2,
    ("PB6", "TIM4_CH1"): 2, ("PB7", "TIM4_CH2"): 2, ("PB8", "TIM4_CH3"): 2, ("PB9", "TIM4_CH4"): 2,
    ("PA0", "TIM5_CH1"): 2, ("PA1", "TIM5_CH2"): 2, ("PA2", "TIM5_CH3"): 2, ("PA3", "TIM5_CH4"): 2,
}

MODE_INPUT, MODE_OUTPUT, MODE_AF = 0, 1, 2
PULL_NONE, PULL_UP = 0, 1
SPEED_FAST = 2  # enough for 115200 baud and 20 kHz PWM
IWDG_MAX_RELOAD = 4095
APB_PRESCALER_BITS = {1: 0, 2: 4, 4: 5, 8: 6, 16: 7}  # RCC_CFGR PPREx
AHB_PRESCALER_BITS = {1: 0, 2: 8, 4: 9, 8: 10, 16: 11}  # RCC_CFGR HPRE (the rest unused here)


@dataclass(frozen=True)
class Pin:
    port: str
    number: int

    @property
    def name(self) -> str:
        return f"P{self.port}{self.number}"


@dataclass(frozen=True)
class PinConfig:
    """What one pin is set to: mode, pull, alternate function (when mode is AF), role."""

    pin: Pin
    mode: int
    pull: int
    af: int
    role: str


@dataclass(frozen=True)
class PortConfig:
    """One GPIO port's fields for the pins the board uses (mask: the bits those fields cover)."""

    port: str
    moder: int
    moder_mask: int
    otyper: int
    otyper_mask: int
    ospeedr: int
    pupdr: int
    afr: tuple[int, int]
    afr_mask: tuple[int, int]


@dataclass(frozen=True)
class Clocks:
    sysclk_hz: int
    hclk_hz: int
    pclk1_hz: int
    pclk2_hz: int
    apb1_timer_hz: int
    vco_in_hz: int
    usb_hz: int
    pll_m_hsi: int


@dataclass(frozen=True)
class Board:
    path: Path
    name: str
    mcu_name: str
    description: str
    raw: dict
    clocks: Clocks
    pins: tuple[PinConfig, ...]

    def section(self, key: str) -> dict:
        return self.raw[key]


# ---- reading and checking -------------------------------------------------------------------

def parse_pin(text: object, where: str, mcu: Mcu) -> Pin:
    m = re.fullmatch(r"P([A-K])(\d{1,2})", str(text))
    if not m or int(m.group(2)) > 15:
        raise BoardError(f"{where}: '{text}' is not a pin name like PA9")
    if m.group(1) not in mcu.ports:
        raise BoardError(f"{where}: {text}: the drivers use ports {', '.join(mcu.ports)} only")
    return Pin(m.group(1), int(m.group(2)))


def _need(table: dict, key: str, where: str, kind: type | tuple[type, ...]) -> object:
    if key not in table:
        raise BoardError(f"{where}: missing '{key}'")
    value = table[key]
    if not isinstance(value, kind) or (kind is int and isinstance(value, bool)):
        raise BoardError(f"{where}.{key}: expected {getattr(kind, '__name__', kind)}, got {value!r}")
    return value


def check_clocks(c: dict, mcu: Mcu, where: str) -> Clocks:
    hse = int(_need(c, "hse_hz", where, int))  # type: ignore[arg-type]
    m, n, p, q = (int(_need(c, k, where, int)) for k in ("pll_m", "pll_n", "pll_p", "pll_q"))  # type: ignore[arg-type]
    _need(c, "hse_bypass", where, bool)
    if not 4_000_000 <= hse <= 26_000_000:
        raise BoardError(f"{where}.hse_hz: {hse} Hz is outside the 4-26 MHz an STM32F4 HSE takes")
    if not 2 <= m <= 63 or not 50 <= n <= 432 or p not in (2, 4, 6, 8) or not 2 <= q <= 15:
        raise BoardError(f"{where}: PLL M={m} N={n} P={p} Q={q} outside M 2-63, N 50-432, P 2/4/6/8, Q 2-15")
    if hse % m:
        raise BoardError(f"{where}: HSE {hse} Hz is not a multiple of pll_m {m}")
    vco_in = hse // m
    if not 1_000_000 <= vco_in <= 2_000_000:
        raise BoardError(f"{where}: VCO input {vco_in} Hz (HSE / M) must be 1-2 MHz (RM0090 6.3.2)")
    if HSI_HZ % vco_in:
        raise BoardError(f"{where}: VCO input {vco_in} Hz does not divide the 16 MHz HSI (the no-crystal fallback)")
    vco = vco_in * n
    if not 100_000_000 <= vco <= 432_000_000:
        raise BoardError(f"{where}: VCO {vco} Hz outside 100-432 MHz")
    sysclk = vco // p
    if sysclk > mcu.max_sysclk_hz:
        raise BoardError(f"{where}: SYSCLK {sysclk} Hz is more than the {mcu.max_sysclk_hz} Hz this part allows")
    ahb, apb1, apb2 = (int(_need(c, k, where, int)) for k in ("ahb_div", "apb1_div", "apb2_div"))  # type: ignore[arg-type]
    if ahb not in AHB_PRESCALER_BITS or apb1 not in APB_PRESCALER_BITS or apb2 not in APB_PRESCALER_BITS:
        raise BoardError(f"{where}: ahb_div/apb1_div/apb2_div must be 1, 2, 4, 8 or 16")
    hclk = sysclk // ahb
    pclk1, pclk2 = hclk // apb1, hclk // apb2
    if pclk1 > mcu.max_pclk1_hz or pclk2 > mcu.max_pclk2_hz:
        raise BoardError(f"{where}: APB1 {pclk1} Hz / APB2 {pclk2} Hz above this part's "
                         f"{mcu.max_pclk1_hz} / {mcu.max_pclk2_hz} Hz")
    ws = int(_need(c, "flash_wait_states", where, int))  # type: ignore[arg-type]
    needed = next((i for i, lim in enumerate(mcu.wait_states_mhz) if hclk <= lim * 1_000_000), None)
    if needed is None or ws < needed:
        raise BoardError(f"{where}.flash_wait_states: {ws} is too few for HCLK {hclk} Hz (needs {needed})")
    timer = pclk1 if apb1 == 1 else 2 * pclk1
    return Clocks(sysclk, hclk, pclk1, pclk2, timer, vco_in, vco // q, HSI_HZ // vco_in)


def collect_pins(raw: dict, mcu: Mcu, name: str) -> tuple[PinConfig, ...]:
    pins: list[PinConfig] = []

    def add(text: object, where: str, mode: int, pull: int, signal: str = "") -> None:
        pin = parse_pin(text, f"{name}: {where}", mcu)
        af = 0
        if mode == MODE_AF:
            if (pin.name, signal) not in ALTERNATE_FUNCTIONS:
                raise BoardError(f"{name}: {where}: {pin.name} cannot carry {signal} (see the datasheet's "
                                 "alternate-function table)")
            af = ALTERNATE_FUNCTIONS[(pin.name, signal)]
        for other in pins:
            if other.pin == pin:
                raise BoardError(f"{name}: {where}: {pin.name} is already {other.role}")
        pins.append(PinConfig(pin, mode, pull, af, where))

    for section in ("link", "hil"):
        s = raw[section]
        usart = _need(s, "usart", f"{name}: [{section}]", str)
        if usart != USARTS[section]:
            raise BoardError(f"{name}: [{section}].usart: the USART driver puts the {section} on "
                             f"{USARTS[section]}, not {usart}")
        _need(s, "baud", f"{name}: [{section}]", int)
        add(s["tx"], f"{section} TX", MODE_AF, PULL_NONE, f"{usart}_TX")
        add(s["rx"], f"{section} RX", MODE_AF, PULL_UP, f"{usart}_RX")

    md = raw["motor_driver"]
    if _need(md, "type", f"{name}: [motor_driver]", str) != "tb6612":
        raise BoardError(f"{name}: [motor_driver].type: only 'tb6612' (IN1/IN2 + PWM per motor, STBY) is driven")
    pwm_timer = str(_need(md, "pwm_timer", f"{name}: [motor_driver]", str))
    if pwm_timer not in TIMERS:
        raise BoardError(f"{name}: [motor_driver].pwm_timer: {pwm_timer} is not one of {', '.join(TIMERS)}")
    channels = set()
    for side in ("left", "right"):
        m = md[side]
        ch = int(_need(m, "channel", f"{name}: motor_driver.{side}", int))  # type: ignore[arg-type]
        if ch not in (1, 2, 3, 4) or ch in channels:
            raise BoardError(f"{name}: motor_driver.{side}.channel: {ch} (channels 1-4, one per motor)")
        channels.add(ch)
        _need(m, "reversed", f"{name}: motor_driver.{side}", bool)
        add(m["pwm"], f"{side} motor PWM", MODE_AF, PULL_NONE, f"{pwm_timer}_CH{ch}")
        add(m["in1"], f"{side} motor IN1", MODE_OUTPUT, PULL_NONE)
        add(m["in2"], f"{side} motor IN2", MODE_OUTPUT, PULL_NONE)
    add(md["standby"], "motor driver STBY", MODE_OUTPUT, PULL_NONE)

    timers_used = {pwm_timer}
    for side in ("left", "right"):
        e = raw["encoders"][side]
        t = str(_need(e, "timer", f"{name}: encoders.{side}", str))
        if t not in TIMERS or TIMERS[t][2] != 32:
            raise BoardError(f"{name}: encoders.{side}.timer: {t} is not a 32-bit timer (TIM2, TIM5): the "
                             "odometry expects counters that wrap at 2^32")
        if t in timers_used:
            raise BoardError(f"{name}: encoders.{side}.timer: {t} is already used")
        timers_used.add(t)
        _need(e, "reversed", f"{name}: encoders.{side}", bool)
        add(e["a"], f"{side} encoder A", MODE_AF, PULL_UP, f"{t}_CH1")
        add(e["b"], f"{side} encoder B", MODE_AF, PULL_UP, f"{t}_CH2")

    led = raw["status_led"].get("pin", "")
    if led:
        add(led, "status LED", MODE_OUTPUT, PULL_NONE)
    return tuple(pins)


def load_board(path: Path) -> Board:
    try:
        raw = tomllib.loads(path.read_text())
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise BoardError(f"{path}: {exc}") from None
    where = path.name
    for key in ("board", "clock", "link", "hil", "motor_driver", "encoders", "status_led", "watchdog", "params"):
        if key not in raw:
            raise BoardError(f"{where}: missing section [{key}]")
    name = str(_need(raw["board"], "name", f"{where}: [board]", str))
    if name != path.stem or not re.fullmatch(r"[a-z][a-z0-9_]*", name):
        raise BoardError(f"{where}: [board].name '{name}' must be the file's name, lower case")
    mcu_name = str(_need(raw["board"], "mcu", f"{where}: [board]", str))
    if mcu_name not in MCUS:
        raise BoardError(f"{where}: [board].mcu '{mcu_name}' is not one of {', '.join(MCUS)}")
    mcu = MCUS[mcu_name]
    clocks = check_clocks(raw["clock"], mcu, f"{where}: [clock]")
    pins = collect_pins(raw, mcu, where)
    pwm_hz = int(_need(raw["motor_driver"], "pwm_hz", f"{where}: [motor_driver]", int))  # type: ignore[arg-type]
    if pwm_hz <= 0 or clocks.apb1_timer_hz % pwm_hz or clocks.apb1_timer_hz // pwm_hz > 65536:
        raise BoardError(f"{where}: pwm_hz {pwm_hz} must divide the {clocks.apb1_timer_hz} Hz timer clock into "
                         "at most 65536 counts")
    timeout = int(_need(raw["watchdog"], "timeout_ms", f"{where}: [watchdog]", int))  # type: ignore[arg-type]
    if not 10 <= timeout <= 30_000:
        raise BoardError(f"{where}: [watchdog].timeout_ms {timeout} outside 10-30000")
    p = raw["params"]
    for key in ("sector", "base", "sector_kb", "capacity"):
        _need(p, key, f"{where}: [params]", int)
    # sectors 0-3 are 16 KB, 4 is 64 KB, 5.. are 128 KB on all three parts
    starts = [0x0800_0000 + 16384 * i for i in range(4)] + [0x0801_0000] + [0x0802_0000 + 131072 * i for i in range(7)]
    sizes = [16] * 4 + [64] + [128] * 7
    if not 4 <= p["sector"] < 12 or starts[p["sector"]] != p["base"] or sizes[p["sector"]] != p["sector_kb"]:
        raise BoardError(f"{where}: [params] sector {p['sector']} is not at 0x{p['base']:08X} with {p['sector_kb']} KB "
                         "(sector 4 = 0x08010000, 64 KB; sectors 0-3 hold the image)")
    if not 16 <= p["capacity"] <= 4096:
        raise BoardError(f"{where}: [params].capacity {p['capacity']} outside 16-4096 bytes")
    return Board(path, name, mcu_name, str(raw["board"].get("description", "")), raw, clocks, pins)


# ---- what the drivers write -----------------------------------------------------------------

def port_configs(board: Board) -> list[PortConfig]:
    out = []
    for port in sorted({pc.pin.port for pc in board.pins}):
        moder = moder_mask = otyper_mask = ospeedr = pupdr = 0
        afr, afr_mask = [0, 0], [0, 0]
        for pc in board.pins:
            if pc.pin.port != port:
                continue
            n = pc.pin.number
            moder |= pc.mode << (2 * n)
            moder_mask |= 3 << (2 * n)
            otyper_mask |= 1 << n  # push-pull (0) everywhere
            ospeedr |= SPEED_FAST << (2 * n)
            pupdr |= pc.pull << (2 * n)
            afr[n >> 3] |= pc.af << (4 * (n & 7))
            afr_mask[n >> 3] |= 0xF << (4 * (n & 7))
        out.append(PortConfig(port, moder, moder_mask, 0, otyper_mask, ospeedr, pupdr, (afr[0], afr[1]),
                              (afr_mask[0], afr_mask[1])))
    return out


def iwdg_setting(timeout_ms: int) -> tuple[int, int]:
    """(PR, RLR): the smallest prescaler 4 << PR whose 12-bit reload fits the timeout at 32 kHz."""
    for pr in range(7):
        reload = timeout_ms * (LSI_HZ // 1000) // (4 << pr)
        if reload <= IWDG_MAX_RELOAD:
            return pr, max(reload, 1)
    return 6, IWDG_MAX_RELOAD


def _pin_macros(prefix: str, text: str) -> list[str]:
    pin = Pin(text[1], int(text[2:]))
    return [f"#define {prefix}_GPIO GPIO{pin.port}_BASE", f"#define {prefix}_PIN {pin.number}u"]


def render_header(board: Board) -> str:
    raw, c = board.raw, board.clocks
    ck, md, enc, led = raw["clock"], raw["motor_driver"], raw["encoders"], raw["status_led"]
    gpio_bits = sum(1 << AHB1ENR_GPIO_BIT[p] for p in sorted({pc.pin.port for pc in board.pins}))
    timers = [md["pwm_timer"], enc["left"]["timer"], enc["right"]["timer"]]
    timer_bits = sum(1 << TIMERS[t][1] for t in timers)
    pr, rlr = iwdg_setting(raw["watchdog"]["timeout_ms"])
    L: list[str] = [
        f"/* Generated by tools/boardgen.py from firmware/boards/{board.name}.toml: do not edit. */",
        f"/* {board.description} */",
        "#ifndef STM32F4_BOARD_H",
        "#define STM32F4_BOARD_H",
        "",
        '#include "regs.h"',
        "",
        f'#define BOARD_NAME "{board.name}"',
        f'#define BOARD_MCU "{board.mcu_name.lower()}"',
        "",
        "/* ---- clock tree ---- */",
        f"#define BOARD_HSE_HZ {ck['hse_hz']}u",
        f"#define BOARD_HSE_BYPASS {int(ck['hse_bypass'])}",
        f"#define BOARD_HSI_HZ {HSI_HZ}u",
        f"#define BOARD_PLL_M_HSE {ck['pll_m']}u /* VCO input {c.vco_in_hz} Hz from the HSE */",
        f"#define BOARD_PLL_M_HSI {c.pll_m_hsi}u /* the same VCO input from the 16 MHz HSI (no crystal) */",
        f"#define BOARD_PLL_N {ck['pll_n']}u",
        f"#define BOARD_PLL_P_BITS {ck['pll_p'] // 2 - 1}u /* P = {ck['pll_p']} */",
        f"#define BOARD_PLL_Q {ck['pll_q']}u /* USB clock {c.usb_hz} Hz */",
        f"#define BOARD_HPRE_BITS {AHB_PRESCALER_BITS[ck['ahb_div']]}u",
        f"#define BOARD_PPRE1_BITS {APB_PRESCALER_BITS[ck['apb1_div']]}u /* APB1 / {ck['apb1_div']} */",
        f"#define BOARD_PPRE2_BITS {APB_PRESCALER_BITS[ck['apb2_div']]}u /* APB2 / {ck['apb2_div']} */",
        f"#define BOARD_FLASH_WAIT_STATES {ck['flash_wait_states']}u",
        f"#define BOARD_SYSCLK_HZ {c.sysclk_hz}u",
        f"#define BOARD_HCLK_HZ {c.hclk_hz}u",
        f"#define BOARD_PCLK1_HZ {c.pclk1_hz}u",
        f"#define BOARD_PCLK2_HZ {c.pclk2_hz}u",
        f"#define BOARD_APB1_TIMER_HZ {c.apb1_timer_hz}u",
        "/* QEMU's netduinoplus2 runs the core (and SysTick) at a fixed 168 MHz whatever the RCC says */",
        "#define BOARD_EMULATOR_SYSCLK_HZ 168000000u",
        "",
        "/* ---- clock enables: every GPIO port and timer the board uses ---- */",
        f"#define BOARD_AHB1ENR_GPIO 0x{gpio_bits:X}u",
        f"#define BOARD_APB1ENR_TIMERS 0x{timer_bits:X}u",
        "",
        "/* ---- serial ports (link: USART1, HIL: USART2) ---- */",
        f"#define BOARD_LINK_BAUD {raw['link']['baud']}u",
        f"#define BOARD_HIL_BAUD {raw['hil']['baud']}u",
        "",
        "/* ---- TB6612 motor driver ---- */",
        f"#define BOARD_PWM_TIMER {md['pwm_timer']}_BASE",
        f"#define BOARD_PWM_HZ {md['pwm_hz']}u",
        f"#define BOARD_PWM_LEFT_CHANNEL {md['left']['channel']}u",
        f"#define BOARD_PWM_RIGHT_CHANNEL {md['right']['channel']}u",
        *_pin_macros("BOARD_AIN1", md["left"]["in1"]), *_pin_macros("BOARD_AIN2", md["left"]["in2"]),
        *_pin_macros("BOARD_BIN1", md["right"]["in1"]), *_pin_macros("BOARD_BIN2", md["right"]["in2"]),
        *_pin_macros("BOARD_STBY", md["standby"]),
        "/* 1: that motor is mounted mirrored; its direction pins are swapped so + duty is forward */",
        f"#define BOARD_LEFT_REVERSED {int(md['left']['reversed'])}",
        f"#define BOARD_RIGHT_REVERSED {int(md['right']['reversed'])}",
        "",
        "/* ---- encoders: 32-bit timers in encoder mode 3; reversed = TI1 inverted (CC1P) ---- */",
        f"#define BOARD_ENC_LEFT_TIMER {enc['left']['timer']}_BASE",
        f"#define BOARD_ENC_LEFT_REVERSED {int(enc['left']['reversed'])}",
        f"#define BOARD_ENC_RIGHT_TIMER {enc['right']['timer']}_BASE",
        f"#define BOARD_ENC_RIGHT_REVERSED {int(enc['right']['reversed'])}",
        "",
        "/* ---- status LED ---- */",
    ]
    if led.get("pin"):
        L += ["#define BOARD_LED_PRESENT 1", *_pin_macros("BOARD_LED", led["pin"]),
              f"#define BOARD_LED_ACTIVE_LOW {int(bool(led.get('active_low', False)))}"]
    else:
        L += ["#define BOARD_LED_PRESENT 0"]
    p = raw["params"]
    L += [
        "",
        "/* ---- independent watchdog (LSI nominal 32 kHz) ---- */",
        f"#define BOARD_WATCHDOG_TIMEOUT_MS {raw['watchdog']['timeout_ms']}u",
        f"#define BOARD_IWDG_PR {pr}u /* prescaler {4 << pr} */",
        f"#define BOARD_IWDG_RLR {rlr}u",
        "",
        f"/* ---- persistent parameters: flash sector {p['sector']} ({p['sector_kb']} KB) ---- */",
        f"#define BOARD_PARAM_SECTOR {p['sector']}u",
        f"#define BOARD_PARAM_BASE 0x{p['base']:08X}u",
        f"#define BOARD_PARAM_CAPACITY {p['capacity']}u",
        "",
        "/* ---- GPIO: each port's fields for the pins above (mask = the bits they cover) ---- */",
        "/* pins:", *(f" *   {pc.pin.name:<5} {pc.role}" for pc in board.pins), " */",
        f"#define BOARD_GPIO_PORT_COUNT {len(port_configs(board))}u",
        "#define BOARD_GPIO_PORTS \\",
        "    { \\",
    ]
    for pc in port_configs(board):
        L.append(f"        {{GPIO{pc.port}_BASE, 0x{pc.moder_mask:08X}u, 0x{pc.moder:08X}u, 0x{pc.otyper_mask:04X}u, "
                 f"0x{pc.otyper:04X}u, 0x{pc.ospeedr:08X}u, 0x{pc.pupdr:08X}u, \\")
        L.append(f"         {{0x{pc.afr_mask[0]:08X}u, 0x{pc.afr_mask[1]:08X}u}}, "
                 f"{{0x{pc.afr[0]:08X}u, 0x{pc.afr[1]:08X}u}}}}, \\")
    L += ["    }", "", "#endif", ""]
    return "\n".join(L)


def board_files(boards_dir: Path = BOARDS_DIR) -> list[Path]:
    return sorted(boards_dir.glob("*.toml"))


def generate(out_root: Path, boards_dir: Path = BOARDS_DIR) -> dict[Path, str]:
    """{path relative to the output root: header text} for every board."""
    return {HEADER_DIR / b.stem / "board.h": render_header(load_board(b)) for b in board_files(boards_dir)}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=ROOT, help="output root (default: the repository)")
    ap.add_argument("--boards", type=Path, default=BOARDS_DIR, help="folder of board descriptions")
    ap.add_argument("--check", action="store_true", help="exit 1 when a generated header is stale")
    ap.add_argument("--list", action="store_true", help="print the board names")
    args = ap.parse_args(argv)
    try:
        if args.list:
            print(" ".join(b.stem for b in board_files(args.boards)))
            return 0
        files = generate(args.out, args.boards)
    except BoardError as exc:
        print(f"boardgen: error: {exc}", file=sys.stderr)
        return 2
    stale = []
    for rel, text in files.items():
        path = args.out / rel
        current = path.read_text() if path.exists() else None
        if args.check:
            if current != text:
                stale.append(str(rel))
        elif current != text:
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(text)
            print(f"boardgen: wrote {rel}")
    if stale:
        print(f"boardgen: stale (run python3 tools/boardgen.py): {', '.join(stale)}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
