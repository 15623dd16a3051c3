"""Issue 14's budget where it is a fact of the sources: the control image's RAM gate (8 KB, the
build fails over it), the reference buffer the host's streaming needs, the USART rings and the
stack (docs/firmware.md, "RAM")."""

from __future__ import annotations

import re

from wmrfil import track
from wmrfil.fil import reference_firmware
from wmrfil.protocol.messages import REF_POSES_SAMPLES_LEN

from .fwbuild import FIRMWARE, make_ok, require_tool

SIZE_LINE = re.compile(r"^SIZE flash=(\d+) ram=(\d+) flash_limit=(\d+) ram_limit=(\d+)$", re.M)
STACK_LINE = re.compile(r"^STACK worst=(\d+) reserved=(\d+) margin=(-?\d+)$", re.M)


def c_define(path: str, name: str) -> int:
    m = re.search(rf"^#define {name} (\d+)u?\b", (FIRMWARE / path).read_text(), re.M)
    assert m, f"{name} not found in {path}"
    return int(m.group(1))


def test_the_reference_buffer_holds_what_the_host_streams_ahead() -> None:
    capacity = c_define("app/control/refbuf.h", "WMR_REFBUF_CAPACITY")
    assert reference_firmware.REFBUF_CAPACITY == capacity  # the twin refuses batches as the C does
    # the host keeps REF_AHEAD samples ahead of the path time; the buffer also holds the pair in
    # use, and a whole batch must fit on top of a full lookahead or the host would see REF_OVERFLOW
    assert track.REF_AHEAD + REF_POSES_SAMPLES_LEN + 2 <= capacity


def test_the_control_image_keeps_to_8_kb_of_ram_with_the_stack_measured() -> None:
    require_tool("arm-none-eabi-gcc")
    out = make_ok("stm32f4", "APP=control", "HIL=0")
    flash, ram, _, ram_limit = map(int, SIZE_LINE.search(out).groups())  # type: ignore[union-attr]
    assert ram_limit == 8192 and ram <= 8192
    worst, reserved, margin = map(int, STACK_LINE.search(out).groups())  # type: ignore[union-attr]
    assert reserved == 3464 and margin >= 0.15 * worst, "the stack margin stated in stm32f405.ld"
    # the RAM is the stack, the USART rings (512 + 512 + 256 + 256) and the app's state
    rings = sum(c_define("targets/stm32f4/usart.c", f"{n}_SIZE") for n in ("LINK_RX", "LINK_TX", "HIL_RX", "HIL_TX"))
    assert rings == 1536 and reserved + rings < ram
