"""Checks of a driver's register accesses (QEMU's MMIO trace, in program order) against a board
file and the reference manual (RM0090). Each check returns the problems it found, one line
each, so a test can show both that a good driver passes and that a broken one fails.

The expected values are worked out here from the board description, independently of
tools/boardgen.py (its own alternate-function table below, from the datasheets' tables).

QEMU's RCC, GPIO, IWDG and flash interface are unimplemented devices: their reads return 0,
so a read-modify-write shows up as a write of the new fields alone, and a flag the driver waits
for never comes up (the drivers' waits are bounded). The timers are modelled.
"""
from __future__ import annotations

import tomllib
from dataclasses import dataclass
from pathlib import Path

from qemu_board import Access

RCC, FLASH_IF, IWDG = 0x4002_3800, 0x4002_3C00, 0x4000_3000
AHB1ENR, APB1ENR, APB2ENR, CSR = RCC + 0x30, RCC + 0x40, RCC + 0x44, RCC + 0x74
GPIO = {"A": 0x4002_0000, "B": 0x4002_0400, "C": 0x4002_0800}
TIMERS = {"TIM2": 0x4000_0000, "TIM3": 0x4000_0400, "TIM4": 0x4000_0800, "TIM5": 0x4000_0C00}
USART1, USART2 = 0x4001_1000, 0x4000_4400
# peripheral base -> (RCC enable register, bit)
CLOCK_OF = {GPIO["A"]: (AHB1ENR, 0), GPIO["B"]: (AHB1ENR, 1), GPIO["C"]: (AHB1ENR, 2),
            TIMERS["TIM2"]: (APB1ENR, 0), TIMERS["TIM3"]: (APB1ENR, 1), TIMERS["TIM4"]: (APB1ENR, 2),
            TIMERS["TIM5"]: (APB1ENR, 3), USART2: (APB1ENR, 17), USART1: (APB2ENR, 4)}
NO_CLOCK_GATE = (RCC, FLASH_IF, IWDG)  # always clocked (IWDG runs on the LSI it starts itself)
# datasheet alternate-function tables (DS8626 table 9, DS10314 table 9, DS10693 table 11)
AF = {"PA9": 7, "PA10": 7, "PA2": 7, "PA3": 7, "PB0": 2, "PB1": 2, "PA15": 1, "PB3": 1, "PA0": 2, "PA1": 2}
KEY1, KEY2 = 0x4567_0123, 0xCDEF_89AB
IWDG_START, IWDG_UNLOCK, IWDG_RELOAD = 0xCCCC, 0x5555, 0xAAAA


@dataclass(frozen=True)
class Pin:
    port: str
    n: int
    mode: int  # 0 input, 1 output, 2 AF
    pull: int  # 0 none, 1 up
    af: int


def board(path: Path) -> dict:
    return tomllib.loads(path.read_text())


def pin(name: str) -> tuple[str, int]:
    return name[1], int(name[2:])


def board_pins(b: dict) -> list[Pin]:
    out = []

    def add(name: str, mode: int, pull: int = 0) -> None:
        port, n = pin(name)
        out.append(Pin(port, n, mode, pull, AF[name] if mode == 2 else 0))
    for s in ("link", "hil"):
        add(b[s]["tx"], 2)
        add(b[s]["rx"], 2, 1)
    md = b["motor_driver"]
    for side in ("left", "right"):
        add(md[side]["pwm"], 2)
        add(md[side]["in1"], 1)
        add(md[side]["in2"], 1)
    add(md["standby"], 1)
    for side in ("left", "right"):
        add(b["encoders"][side]["a"], 2, 1)
        add(b["encoders"][side]["b"], 2, 1)
    if b["status_led"].get("pin"):
        add(b["status_led"]["pin"], 1)
    return out


def timer_clock_hz(b: dict) -> int:
    c = b["clock"]
    hclk = c["hse_hz"] // c["pll_m"] * c["pll_n"] // c["pll_p"] // c["ahb_div"]
    pclk1 = hclk // c["apb1_div"]
    return pclk1 if c["apb1_div"] == 1 else 2 * pclk1


def iwdg_expected(timeout_ms: int) -> tuple[int, int]:
    """RM0090 table 107: period = 4 * 2^PR * (RLR + 1) / 32 kHz; the smallest PR that fits."""
    pr = 0
    while timeout_ms * 32 // (4 << pr) > 4095:
        pr += 1
    return pr, timeout_ms * 32 // (4 << pr)


def writes(trace: list[Access], addr: int) -> list[int]:
    return [a.value for a in trace if a.write and a.addr == addr]


def last_write(trace: list[Access], addr: int) -> int | None:
    w = writes(trace, addr)
    return w[-1] if w else None


def index_of(trace: list[Access], addr: int, value: int | None = None, start: int = 0) -> int:
    for i in range(start, len(trace)):
        a = trace[i]
        if a.write and a.addr == addr and (value is None or a.value == value):
            return i
    return -1


# ---- the checks ------------------------------------------------------------------------------

def check_clocks_before_access(trace: list[Access]) -> list[str]:
    enabled: dict[int, int] = {AHB1ENR: 0, APB1ENR: 0, APB2ENR: 0}
    problems, seen = [], set()
    for a in trace:
        if a.write and a.addr in enabled:
            enabled[a.addr] |= a.value  # RCC reads 0 under QEMU: a write shows the bits it sets
            continue
        base = a.addr & ~0x3FF
        if base in NO_CLOCK_GATE or base in seen:
            continue
        if base not in CLOCK_OF:
            problems.append(f"access to 0x{a.addr:08X}: a peripheral the board does not use")
            seen.add(base)
            continue
        reg, bit = CLOCK_OF[base]
        if not enabled[reg] >> bit & 1:
            problems.append(f"first access to 0x{base:08X} (offset 0x{a.addr - base:X}) before its clock "
                            f"(RCC 0x{reg:08X} bit {bit}) was enabled")
        seen.add(base)
    return problems


def check_pins(trace: list[Access], b: dict) -> list[str]:
    problems = []
    for port in sorted({p.port for p in board_pins(b)}):
        base, pins = GPIO[port], [p for p in board_pins(b) if p.port == port]
        fields = {"MODER": (0x00, 2, lambda p: p.mode), "OTYPER": (0x04, 1, lambda p: 0),
                  "PUPDR": (0x0C, 2, lambda p: p.pull)}
        for name, (off, width, value) in fields.items():
            got = last_write(trace, base + off)
            for p in pins:
                want = value(p)
                have = None if got is None else (got >> (width * p.n)) & ((1 << width) - 1)
                if have != want and not (have is None and want == 0):
                    problems.append(f"P{port}{p.n} {name} = {have}, the board file says {want}")
        for p in pins:
            if p.mode != 2:
                continue
            got = last_write(trace, base + 0x20 + 4 * (p.n >> 3))
            have = None if got is None else (got >> (4 * (p.n & 7))) & 0xF
            if have != p.af:
                problems.append(f"P{port}{p.n} AFR = {have}, its function needs AF{p.af}")
        # an output pin gets its (safe, low) level before it becomes an output
        moder_at = index_of(trace, base + 0x00)
        for p in pins:
            if p.mode == 1:
                preset = index_of(trace, base + 0x18)
                if preset < 0 or moder_at < 0 or preset > moder_at:
                    problems.append(f"P{port}{p.n} became an output before its level was set (BSRR)")
    return problems


def check_pwm(trace: list[Access], b: dict, duty: tuple[float, float] | None = None) -> list[str]:
    md = b["motor_driver"]
    tim = TIMERS[md["pwm_timer"]]
    psc, arr = last_write(trace, tim + 0x28), last_write(trace, tim + 0x2C)
    problems = []
    if psc is None or arr is None:
        return [f"{md['pwm_timer']}: PSC or ARR never written"]
    f = timer_clock_hz(b) / ((psc + 1) * (arr + 1))
    if f != md["pwm_hz"]:
        problems.append(f"PWM at {f:g} Hz (PSC {psc}, ARR {arr}), the board file says {md['pwm_hz']} Hz")
    for side in ("left", "right"):
        ch = md[side]["channel"]
        ccmr = last_write(trace, tim + (0x18 if ch <= 2 else 0x1C)) or 0
        field = ccmr >> (8 * ((ch - 1) & 1)) & 0xFF
        if field >> 4 & 7 != 6 or not field >> 3 & 1:
            problems.append(f"{side} channel {ch}: CCMR field 0x{field:02X} is not PWM mode 1 with preload")
        if not (last_write(trace, tim + 0x20) or 0) >> (4 * (ch - 1)) & 1:
            problems.append(f"{side} channel {ch}: output not enabled in CCER")
    cr1 = last_write(trace, tim) or 0
    if cr1 & 0x81 != 0x81:
        problems.append(f"{md['pwm_timer']} CR1 0x{cr1:X}: counter or ARR preload not on")
    if duty is not None:
        for side, d in zip(("left", "right"), duty):
            ch = md[side]["channel"]
            want = int(abs(d) * (arr + 1) + 0.5)
            got = last_write(trace, tim + 0x34 + 4 * (ch - 1))
            if got != want:
                problems.append(f"{side} CCR{ch} = {got}, duty {d:.5f} of {arr + 1} counts is {want}")
    return problems


def check_direction(trace: list[Access], b: dict, duty: tuple[float, float]) -> list[str]:
    """The IN1/IN2 levels after the last tick: forward is IN1 high, swapped on a reversed motor."""
    problems = []
    md = b["motor_driver"]
    for side, d in zip(("left", "right"), duty):
        forward = (d > 0) != md[side]["reversed"]
        for name, level in (("in1", forward), ("in2", not forward)):
            port, n = pin(md[side][name])
            bsrr = [v for v in writes(trace, GPIO[port] + 0x18) if v & (1 << n | 1 << (n + 16))]
            got = bool(bsrr and bsrr[-1] & (1 << n))
            if not bsrr or got != level:
                problems.append(f"{side} {name.upper()} ({md[side][name]}) is {'high' if got else 'low'}, "
                                f"duty {d:+.3f} needs {'high' if level else 'low'}")
    return problems


def check_encoders(trace: list[Access], b: dict) -> list[str]:
    problems = []
    for side in ("left", "right"):
        e = b["encoders"][side]
        tim = TIMERS[e["timer"]]
        smcr, ccmr1, ccer = (last_write(trace, tim + o) for o in (0x08, 0x18, 0x20))
        if smcr is None or smcr & 7 != 3:
            problems.append(f"{side} encoder {e['timer']}: SMCR {smcr} is not encoder mode 3 (x4)")
        if ccmr1 is None or ccmr1 & 3 != 1 or ccmr1 >> 8 & 3 != 1:
            problems.append(f"{side} encoder {e['timer']}: CCMR1 {ccmr1} does not map TI1/TI2 to IC1/IC2")
        want = 0x2 if e["reversed"] else 0x0
        if ccer is None or ccer & 0xAA != want:
            problems.append(f"{side} encoder {e['timer']}: CCER polarity 0x{(ccer or 0) & 0xAA:X}, the board file "
                            f"({'reversed' if e['reversed'] else 'not reversed'}) needs 0x{want:X}")
        if last_write(trace, tim + 0x2C) != 0xFFFF_FFFF or not (last_write(trace, tim) or 0) & 1:
            problems.append(f"{side} encoder {e['timer']}: not counting over the full 32 bits")
    return problems


def check_watchdog(trace: list[Access], b: dict, tick_addr: int) -> list[str]:
    """Start, unlock, PR and RLR for the board's timeout, reload; a refresh between every two ticks."""
    problems = []
    pr, rlr = iwdg_expected(b["watchdog"]["timeout_ms"])
    kr = IWDG
    start = index_of(trace, kr, IWDG_START)
    unlock = index_of(trace, kr, IWDG_UNLOCK, max(start, 0))
    first_pr = index_of(trace, IWDG + 4, None, max(unlock, 0))
    first_rlr = index_of(trace, IWDG + 8, None, max(unlock, 0))
    reload = index_of(trace, kr, IWDG_RELOAD, max(first_rlr, 0))
    if min(start, unlock, first_pr, first_rlr) < 0 or not start < unlock < min(first_pr, first_rlr):
        problems.append("IWDG: not started (0xCCCC) then unlocked (0x5555) before PR and RLR were written")
    elif trace[first_pr].value != pr or trace[first_rlr].value != rlr:
        problems.append(f"IWDG: PR {trace[first_pr].value} RLR {trace[first_rlr].value}; "
                        f"{b['watchdog']['timeout_ms']} ms needs PR {pr} RLR {rlr}")
    if reload < 0:
        problems.append("IWDG: never reloaded (0xAAAA) after the set-up")
    ticks = [i for i, a in enumerate(trace) if a.write and a.addr == tick_addr and i > reload]  # the loop's
    refreshes = [i for i, a in enumerate(trace) if a.write and a.addr == kr and a.value == IWDG_RELOAD]
    if len(ticks) < 3:
        problems.append(f"only {len(ticks)} control ticks seen")
    for t0, t1 in zip(ticks, ticks[1:]):
        if not any(t0 < r < t1 for r in refreshes):
            problems.append(f"IWDG: no refresh between two ticks (trace entries {t0} and {t1})")
            break
    return problems


def check_reset_cause(trace: list[Access]) -> list[str]:
    csr_read = next((i for i, a in enumerate(trace) if not a.write and a.addr == CSR), -1)
    clear = next((i for i, a in enumerate(trace) if a.write and a.addr == CSR and a.value >> 24 & 1), -1)
    first_cr = next((i for i, a in enumerate(trace) if a.addr == RCC), len(trace))
    if not 0 <= csr_read < clear < first_cr:
        return ["RCC_CSR: reset flags not read and cleared (RMVF) before the clock set-up"]
    return []


def check_flash_params(trace: list[Access], b: dict) -> list[str]:
    """Unlock (keys, or CR read unlocked), data cache off, errors cleared, sector erase, word
    programming, lock, data cache reset; the watchdog stretched around it and put back."""
    acr, keyr, sr, cr = FLASH_IF, FLASH_IF + 4, FLASH_IF + 0x0C, FLASH_IF + 0x10
    ops = [(i, a) for i, a in enumerate(trace) if FLASH_IF <= a.addr < FLASH_IF + 0x20]
    if not ops:
        return ["flash interface never accessed (no parameter write)"]
    problems = []
    sector = b["params"]["sector"]
    erase = 0x200 | 0x2 | sector << 3
    i_erase = index_of(trace, cr, erase)
    i_start = index_of(trace, cr, erase | 1 << 16, max(i_erase, 0))
    if i_erase < 0 or i_start < 0:
        problems.append(f"no sector erase: CR = PSIZE x32 | SER | SNB {sector}, then | STRT")
        return problems
    keys = [a.value for _, a in ops if a.write and a.addr == keyr and _ < i_erase]
    read_unlocked = any(not a.write and a.addr == cr and not a.value >> 31 for _, a in ops if _ < i_erase)
    if keys != [KEY1, KEY2] and not read_unlocked:
        problems.append("erase without unlocking (KEYR 0x45670123, 0xCDEF89AB, or CR read unlocked)")
    dc_off = [a.value for _, a in ops if a.write and a.addr == acr and _ < i_erase]
    if not dc_off or dc_off[-1] & 1 << 10:
        problems.append("data cache (ACR DCEN) not off before the erase")
    if 0xF2 not in [a.value for _, a in ops if a.write and a.addr == sr and _ < i_erase]:
        problems.append("stale error flags (SR 0xF2) not cleared before the erase")
    i_pg = index_of(trace, cr, 0x201, i_start)
    if i_pg < 0:
        problems.append("no word programming (CR = PSIZE x32 | PG) after the erase")
    i_lock = index_of(trace, cr, 0x8000_0000, max(i_pg, i_start))
    if i_lock < 0:
        problems.append("flash not locked again (CR LOCK) after the write")
    else:
        dcrst = index_of(trace, acr, None, i_lock)
        if dcrst < 0 or not trace[dcrst].value >> 12 & 1:
            problems.append("data cache not reset (ACR DCRST) after the write")
    pr_writes = [(i, a.value) for i, a in enumerate(trace) if a.write and a.addr == IWDG + 4]
    if not any(v == 6 and i < i_erase for i, v in pr_writes):
        problems.append("watchdog not stretched (PR 6) before the erase")
    pr, _ = iwdg_expected(b["watchdog"]["timeout_ms"])
    if not any(v == pr and i > max(i_lock, 0) for i, v in pr_writes):
        problems.append(f"watchdog not put back (PR {pr}) after the write")
    return problems


def check_clock_tree_on_emulator(trace: list[Access]) -> list[str]:
    """QEMU's RCC reads 0: HSION written, read back 0, and the set-up stops there (deliberate:
    no HSE start, no PLL, no wait on a flag that never comes up; docs/boards.md)."""
    cr = [a for a in trace if a.addr == RCC]
    first_write = next((a for a in cr if a.write), None)
    if first_write is None or not first_write.value & 1:
        return ["RCC_CR: HSION not the first thing written"]
    if any(a.write and a.value & (1 << 16 | 1 << 24) for a in cr):
        return ["RCC_CR: HSE or PLL started on an RCC that reads 0 (emulator): it would wait on a flag that never comes"]
    if len([a for a in cr if not a.write]) > 2:
        return [f"RCC_CR read {len([a for a in cr if not a.write])} times: polling a ready flag QEMU never sets"]
    return []
