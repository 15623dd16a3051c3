"""Fault injection on the emulated robot's link: a proxy between the host's port and the
firmware's, stepped with the lockstep, that echoes, adds noise, drops, duplicates, delays,
reorders, truncates or silences frames (issue 12's campaign; docs/firmware-app.md has the figures).

    robot = EmulatedRobot(...).start()
    with FaultyLink(robot.link_path, Fault("drop", rate=0.2), tick=lambda: robot.lockstep.tick_count) as fl:
        link = Link(fl.host_path)
        ... before each robot.step(1): fl.to_firmware() ...

`step(advance)` forwards what the host wrote and then runs one base tick (advance), holding a
lock; when no step came for a while (the host waits for a reply, e.g. before the first tick) a
background thread forwards too, under the same lock. So no frame is forwarded while a tick runs,
and the proxy knows the tick that drains every frame (a frame forwarded while tick_count is n
arrives after tick n - 1 and acts on tick n). The same thread moves firmware-to-host bytes (and
the echo). Faults are seeded and counted in firmware ticks; noise is added in each step (rate x
0.1 s of line time), so not before the first tick. Frame decisions and noise draw from separate
seeded generators, so a run is reproducible.
"""
from __future__ import annotations

import os
import random
import threading
import time
import tty
from dataclasses import dataclass, field
from typing import Callable

from ..protocol import FrameDecoder
from .link_bridge import read_available, write_all
from ..protocol.messages import CONTROL_PERIOD_S

FAULT_KINDS = ("none", "echo", "noise", "drop", "duplicate", "delay", "reorder", "partial", "silence")
BASE_PERIOD_S = CONTROL_PERIOD_S  # the campaign's robot runs its base tick at the control rate (PD 10 Hz)
LINE_BAUD = 115200  # the link's UART, 8N1: 10 bits a byte
LINE_BYTES_PER_TICK = round(LINE_BAUD / 10 * BASE_PERIOD_S)  # the byte slots noise can land in, a tick
BACKGROUND_AFTER_S = 0.1  # the background thread forwards only when no step came for this long


@dataclass(frozen=True)
class Fault:
    """kind: one of FAULT_KINDS. rate: noise bytes per second (noise), else the probability per
    host frame (drop, duplicate, delay, reorder, partial). delay_ticks: how long a delayed frame
    is held. after_ticks: silence (and every other fault) starts at this firmware tick. echo: the
    firmware's frames also come back to it (with any kind: silence + echo is issue 12's storm)."""

    kind: str = "none"
    rate: float = 0.0
    delay_ticks: int = 2
    after_ticks: int = 0
    seed: int = 12
    echo: bool = False
    between_frames: bool = False  # noise: only in the gaps between frames (never inside one)

    def __post_init__(self) -> None:
        if self.kind not in FAULT_KINDS:
            raise ValueError(f"unknown fault '{self.kind}' (known: {', '.join(FAULT_KINDS)})")
        if self.rate < 0 or (self.kind != "noise" and self.rate > 1):
            raise ValueError(f"fault rate {self.rate} out of range")


@dataclass
class FaultCounts:
    host_frames: int = 0       # frames the host sent
    forwarded_intact: int = 0  # ... that reached the firmware whole (duplicates counted once each)
    noise_bytes: int = 0
    echoed_bytes: int = 0
    last_intact_tick: int = -1  # firmware tick that drained the last intact host frame
    last_intact_written: int = -1  # the tick before which the host wrote that frame (earlier if held)


def split_frames(data: bytes) -> tuple[list[bytes], bytes]:
    """Whole frames (0x00 chunk 0x00, delimiters kept) and the incomplete rest."""
    frames, rest = [], data
    while True:
        start = rest.find(b"\x00")
        if start < 0:
            return frames, rest
        end = rest.find(b"\x00", start + 1)
        while end == start + 1:  # an empty chunk: the second 0x00 opens the next frame
            start, end = end, rest.find(b"\x00", end + 1)
        if end < 0:
            return frames, rest[start:]
        frames.append(rest[start:end + 1])
        rest = rest[end + 1:]


@dataclass
class FaultyLink:
    firmware_path: str
    fault: Fault
    tick: Callable[[], int]  # the firmware tick about to run (lockstep.tick_count)
    counts: FaultCounts = field(default_factory=FaultCounts)

    def __post_init__(self) -> None:
        self._rng = random.Random(self.fault.seed)  # per-frame decisions
        self._noise_rng = random.Random(self.fault.seed + 1)
        self._last_step = 0.0  # time.monotonic() of the last step
        self._fw = os.open(self.firmware_path, os.O_RDWR | os.O_NOCTTY | os.O_NONBLOCK)
        tty.setraw(self._fw)
        self._host_master, host_slave = os.openpty()
        tty.setraw(host_slave)
        os.set_blocking(self._host_master, False)
        self.host_path = os.ttyname(host_slave)
        self._host_slave = host_slave
        self._pending = b""          # host bytes of an incomplete frame
        self._held: list[tuple[int, bytes, int]] = []  # (release tick, frame, written): delay, reorder
        self._stop = threading.Event()
        self._lock = threading.Lock()       # writes
        self._step_lock = threading.Lock()  # no forwarding while a tick runs
        self._cut = False  # the host is gone: nothing more is forwarded
        self._thread = threading.Thread(target=self._to_host_loop, daemon=True)
        self._thread.start()

    # -- life cycle ------------------------------------------------------------------------
    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=2)
        for fd in (self._fw, self._host_master, self._host_slave):
            try:
                os.close(fd)
            except OSError:
                pass

    def __enter__(self) -> "FaultyLink":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # -- host -> firmware (synchronous) ----------------------------------------------------
    def _active(self, tick: int) -> bool:
        return tick >= self.fault.after_ticks

    def cut(self) -> None:
        """From now on the host is gone: nothing it wrote reaches the firmware."""
        with self._step_lock:
            self._to_firmware()
            self._cut = True

    def step(self, advance: Callable[[], None]) -> None:
        """Forward what the host wrote, then run one base tick."""
        with self._step_lock:
            self._to_firmware(noise=True)
            advance()
            self._last_step = time.monotonic()

    def _to_firmware(self, noise: bool = False) -> None:
        """Forward what the host wrote, with the fault (the lock is held)."""
        tick = self.tick()
        try:
            data = os.read(self._host_master, 65536)
        except (BlockingIOError, OSError):
            data = b""
        if self._cut:
            return
        frames, self._pending = split_frames(self._pending + data)
        self.counts.host_frames += len(frames)
        kind, active, rng = self.fault.kind, self._active(tick), self._rng
        out: list[bytes] = []
        written: dict[bytes, int] = {f: tick for f in frames}  # frames carry a sequence number: unique
        for f in frames:
            hit = active and rng.random() < self.fault.rate
            if not active or kind in ("none", "echo", "noise"):
                out.append(f)
            elif kind == "silence":
                continue
            elif kind == "drop":
                if not hit:
                    out.append(f)
            elif kind == "duplicate":
                out += [f, f] if hit else [f]
            elif kind == "partial":
                if hit:  # the frame is cut short; the next frame's leading 0x00 ends the stub
                    out.append(f[:rng.randrange(2, max(3, len(f) - 1))])
                else:
                    out.append(f)
            elif kind in ("delay", "reorder"):
                if hit:
                    self._held.append((tick + (self.fault.delay_ticks if kind == "delay" else 1), f, tick))
                else:
                    out.append(f)
        due = [f for t, f, _ in self._held if t <= tick]
        written.update((f, w) for t, f, w in self._held if t <= tick)
        self._held = [h for h in self._held if h[0] > tick]
        out += due  # after this tick's frames: a held frame arrives late, out of order
        stream = b"".join(out)
        if active and kind == "noise" and noise:
            gaps = [0]
            for f in out:
                gaps.append(gaps[-1] + len(f))
            stream = self._add_noise(stream, gaps if self.fault.between_frames else None)
        intact = len(FrameDecoder().feed(stream))  # what the firmware will take as valid frames
        if intact:
            self.counts.forwarded_intact += intact
            self.counts.last_intact_tick = tick
            whole = [f for f in out if f in written and f in stream]  # not cut short, no noise inside
            if whole:
                self.counts.last_intact_written = written[whole[-1]]
        if stream:
            self._write(self._fw, stream)

    def _add_noise(self, stream: bytes, gaps: list[int] | None = None) -> bytes:
        """Noise bytes at `rate` per second, each in a random byte slot of this tick's line time:
        inside the traffic (it corrupts the frame it lands in) or in the idle time after it; with
        `gaps` (the offsets between frames) only there."""
        rng = self._noise_rng
        expected = self.fault.rate * BASE_PERIOD_S
        n = int(expected) + (1 if rng.random() < expected - int(expected) else 0)
        if gaps is not None:
            pieces = [bytearray(stream[a:b]) for a, b in zip(gaps, gaps[1:])] + [bytearray()]
            for _ in range(n):
                pieces[rng.randrange(len(pieces))][:0] = bytes([rng.randrange(256)])
            self.counts.noise_bytes += n
            return b"".join(bytes(piece) for piece in pieces)
        buf = bytearray(stream)
        for _ in range(n):
            slot = rng.randrange(LINE_BYTES_PER_TICK)
            buf[min(slot, len(buf)):min(slot, len(buf))] = bytes([rng.randrange(256)])
        self.counts.noise_bytes += n
        return bytes(buf)

    # -- firmware -> host (background) -----------------------------------------------------
    def _to_host_loop(self) -> None:
        import select
        while not self._stop.is_set():
            try:
                ready, _, _ = select.select([self._fw], [], [], 0.02)
            except (OSError, ValueError):
                return
            idle = time.monotonic() - self._last_step > BACKGROUND_AFTER_S
            if idle and self._step_lock.acquire(blocking=False):
                try:
                    self._to_firmware()
                finally:
                    self._step_lock.release()
            if not ready:
                continue
            data = read_available(self._fw, 65536)
            if data is None:
                return
            if not data:
                continue
            self._write(self._host_master, data)
            if (self.fault.kind == "echo" or self.fault.echo) and self._active(self.tick()):
                self._write(self._fw, data)  # an echoing port returns what the firmware sends
                self.counts.echoed_bytes += len(data)

    def _write(self, fd: int, data: bytes) -> None:
        with self._lock:
            write_all(fd, data)
