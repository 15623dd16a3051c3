"""Issue 12 defect 9: `host-tool emulate --target qemu` died in 8 of 10 starts ("firmware did not
answer HIL tick 0 within 5 s"): the first sensor sample went out while the guest was still setting
up its UART and was never resent. The emulator now resends it until the guest answers."""
from __future__ import annotations

import time

from wmrfil.fil.emulated_robot import EmulatedRobot, build_firmware

STARTS = 20


def test_the_qemu_robot_starts_twenty_times_in_twenty() -> None:
    image = build_firmware("qemu")
    started = time.monotonic()
    for k in range(STARTS):
        with EmulatedRobot(target="qemu", firmware_path=image) as robot:
            robot.step(2)  # tick 0 answered, and the next one in lockstep
            assert robot.lockstep is not None and robot.lockstep.tick_count == 2, k
    print(f"[qemu start] {STARTS} of {STARTS} starts in {time.monotonic() - started:.1f} s")
