"""Keyboard driving: keys -> velocity targets within the robot's limits, sent at 10 Hz.

`TeleopState.press(key)` is the pure part (tested directly); `run_teleop` drives a link with keys
from a terminal (cbreak mode, arrows or WASD) or from a script (one key per control period).
"""
from __future__ import annotations

import os
import select
import sys
import termios
import time
import tty
from dataclasses import dataclass, replace
from typing import Callable, Iterator

from .link import Link
from .errors import InputError
from .protocol import Estop, EstopAction, FaultFlags, Mode, Telemetry, VelocityCmd
from .protocol.messages import CONTROL_PERIOD_S

ARROWS = {"\x1b[A": "up", "\x1b[B": "down", "\x1b[C": "right", "\x1b[D": "left"}
KEYMAP = {"w": "up", "s": "down", "a": "left", "d": "right", " ": "stop", "q": "quit", "\x1b": "quit",
          **ARROWS}
HELP = "teleop: arrows or WASD drive, space stops, q or ESC quits (and sends ESTOP)"


@dataclass(frozen=True)
class TeleopState:
    u_max: float  # the robot's speed limits, as its firmware has them (cmd_teleop reads them)
    w_max: float
    u: float = 0.0
    w: float = 0.0
    u_step: float = 0.05
    w_step: float = 0.25
    quit: bool = False

    def press(self, key: str) -> "TeleopState":
        action = KEYMAP.get(key.lower() if len(key) == 1 else key)
        clamp = lambda x, m: max(-m, min(m, x))  # noqa: E731
        if action == "up":
            return replace(self, u=clamp(round(self.u + self.u_step, 6), self.u_max))
        if action == "down":
            return replace(self, u=clamp(round(self.u - self.u_step, 6), self.u_max))
        if action == "left":
            return replace(self, w=clamp(round(self.w + self.w_step, 6), self.w_max))
        if action == "right":
            return replace(self, w=clamp(round(self.w - self.w_step, 6), self.w_max))
        if action == "stop":
            return replace(self, u=0.0, w=0.0)
        if action == "quit":
            return replace(self, u=0.0, w=0.0, quit=True)
        return self


def telemetry_line(tm: Telemetry, state: TeleopState) -> str:
    faults = [f.name for f in FaultFlags if tm.fault_flags & f] or ["none"]
    return (f"x_c {tm.x_c:6.2f} y_c {tm.y_c:6.2f} psi {tm.psi:5.2f}  asked u {state.u:5.2f} w {state.w:5.2f}  "
            f"u_cmd {tm.u_cmd:5.2f} w_cmd {tm.w_cmd:5.2f}  wheel_l {tm.wheel_l:5.1f} wheel_r {tm.wheel_r:5.1f} rad/s  "
            f"{Mode(tm.mode).name}  faults {','.join(faults)}")


def terminal_keys(stop: Callable[[], bool]) -> Iterator[str | None]:
    """Keys from a terminal in cbreak mode (restored on exit); None when no key this period."""
    fd = sys.stdin.fileno()
    saved = termios.tcgetattr(fd)
    tty.setcbreak(fd)  # TCSAFLUSH: keys typed while connecting are dropped, so none can move the robot late
    try:
        while not stop():
            ready, _, _ = select.select([fd], [], [], 0.1)
            if not ready:
                yield None
                continue
            data = os.read(fd, 64).decode(errors="ignore")
            while data:  # every key of the read, arrows as one key each
                key = data[:3] if data[:3] in ARROWS else data[0]
                data = data[len(key):]
                yield key
    finally:
        termios.tcsetattr(fd, termios.TCSADRAIN, saved)


def scripted_keys(script: str) -> Iterator[str | None]:
    """One key (or '.' for none) per control period; arrows as <up> <down> <left> <right>.
    The whole script is checked first: an unknown key is an InputError naming it."""
    keys: list[str | None] = []
    i = 0
    while i < len(script):
        for name, seq in (("<up>", "\x1b[A"), ("<down>", "\x1b[B"), ("<right>", "\x1b[C"), ("<left>", "\x1b[D")):
            if script.startswith(name, i):
                keys.append(seq)
                i += len(name)
                break
        else:
            key = script[i]
            if key != "." and KEYMAP.get(key.lower()) is None:
                raise InputError(f"--keys: unknown key {key!r} at position {i + 1} (known: w a s d, space, q, "
                                 f"<up> <down> <left> <right>, and '.' for none)")
            keys.append(None if key == "." else key)
            i += 1
    keys.append("q")
    return iter(keys)


def run_teleop(link: Link, keys: Iterator[str | None], state: TeleopState,
               show: Callable[[str], None], on_telemetry: Callable[[Telemetry], None] | None = None,
               tick: Callable[[], None] | None = None, realtime: bool = True, period: float = CONTROL_PERIOD_S) -> TeleopState:
    """Drive until quit: send the target every period (keeps the command alive), show telemetry.

    `tick` advances an in-process emulated robot by one control period (lockstep); `realtime`
    paces the loop to the wall clock (a person at the keyboard; off for scripts on the emulator).
    """
    link.handshake()
    next_send = time.monotonic()
    for key in keys:
        if key is not None:
            state = state.press(key)
        if state.quit:
            break
        if realtime:
            time.sleep(max(0.0, next_send - time.monotonic()))
        next_send += period
        link.send(VelocityCmd(u=state.u, w=state.w))  # also the keep-alive: it restarts the firmware's timeout
        if tick is not None:
            tick()
        for msg in link.messages(0.02 if tick is None else 0.2):
            if isinstance(msg, Telemetry):
                if on_telemetry:
                    on_telemetry(msg)
                show(telemetry_line(msg, state))
    link.request(Estop(action=int(EstopAction.ENGAGE)), (), "ESTOP")
    if tick is not None:
        tick()
    for msg in link.messages(0.2):
        if isinstance(msg, Telemetry) and on_telemetry:
            on_telemetry(msg)
    return state
