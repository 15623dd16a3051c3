"""Run the lockstep's two ends on one CPU: the host thread that ticks and the firmware process.

Lockstep is a ping-pong: the host writes a sample and waits, the firmware answers and waits. On
two CPUs each hand-over wakes a task on the other CPU (an inter-processor interrupt, in a VM a
trap to the hypervisor, and a wait for that CPU if it runs something else); on one CPU the task
that blocks hands the CPU straight to the one it woke. Measured on the 2-core VM of this project
under load (docs/emulator.md, "Lockstep speed"): the native 30 s circle ran about 4x faster
pinned. Nothing runs in parallel in lockstep, so nothing is lost.
"""
from __future__ import annotations

import os
import threading
from dataclasses import dataclass


def current_cpu() -> int | None:
    """The CPU the calling thread runs on now (Linux), else None."""
    try:
        with open("/proc/thread-self/stat", encoding="ascii") as f:
            fields = f.read().rsplit(")", 1)[1].split()
        return int(fields[36])  # field 39 of stat(5); fields[0] is field 3
    except (OSError, IndexError, ValueError):
        return None


@dataclass
class CpuShare:
    """Pins the calling thread and every thread of a process to the CPU the caller is on;
    `release()` gives the caller back its former CPUs (the process keeps the pin: it is ours and
    ends with the robot). A no-op where affinity cannot be set or only one CPU is allowed."""

    pid: int
    thread_id: int = 0
    before: frozenset[int] = frozenset()
    cpu: int | None = None

    def __post_init__(self) -> None:
        if not hasattr(os, "sched_setaffinity"):
            return
        allowed = os.sched_getaffinity(0)
        cpu = current_cpu()
        if len(allowed) < 2 or cpu is None or cpu not in allowed:
            return
        try:
            for tid in os.listdir(f"/proc/{self.pid}/task"):
                os.sched_setaffinity(int(tid), {cpu})
            self.thread_id, self.before = threading.get_native_id(), frozenset(allowed)
            os.sched_setaffinity(0, {cpu})
            self.cpu = cpu
        except (OSError, ValueError):
            self.cpu = None  # the process went away, or the kernel refused: run unpinned

    def release(self) -> None:
        if self.cpu is None:
            return
        try:
            os.sched_setaffinity(self.thread_id, self.before)
        except OSError:
            pass
        self.cpu = None
