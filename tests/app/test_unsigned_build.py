"""The build without the signed link (SIGNED_LINK=0, firmware/config.mk; docs/firmware.md,
"The budget"): both builds within issue 14's 28 KB (the size gate), the signed link's own cost
within issue 15's 2 KB, no MAC code in the unsigned build, and on the native build: unsigned frames act as on a robot with no
key, a signed frame is dropped and counted, LINK_STATUS says no key, KEY_SET is refused."""
from __future__ import annotations

import re
import subprocess

import pytest

from wmrfil.protocol import Nack, Telemetry, Version, VersionRequest
from wmrfil.protocol.messages import KeyAction, KeySet, KeyState, LinkStatus, LinkStatusRequest
from wmrfil.signing.campaign import _body, wire
from wmrfil.signing.mac import sign_frame, timestamp

from .harness import FIRMWARE, AppUnderTest, configure_robot
from .test_build import SIZE_LINE, emitted_functions

SIGNED_COST_LIMIT = 2048  # issue 15: the signed link may add at most 2 KB over issue 14's 28 KB


def _make(*settings: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(["make", "-C", str(FIRMWARE), "--no-print-directory", *settings], capture_output=True,
                          text=True, timeout=300)


def _flash(*settings: str) -> tuple[int, int]:
    proc = _make("stm32f4", *settings)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    m = SIZE_LINE.search(proc.stdout)
    assert m, proc.stdout
    flash, _, limit, _ = map(int, m.groups())
    return flash, limit


def test_the_unsigned_and_signed_images_keep_their_budgets() -> None:
    unsigned, unsigned_limit = _flash("SIGNED_LINK=0")
    signed, signed_limit = _flash("SIGNED_LINK=1")
    assert (unsigned_limit, signed_limit) == (28672, 28672)  # the gates: config.mk's FLASH_LIMIT
    assert unsigned <= unsigned_limit and signed <= signed_limit
    # the link's own cost, issue 15's 2 KB (host-tool bench row 7): 2,000 B on the tree this test
    # came with (docs/firmware.md, "The budget")
    print(f"\n[signed link] {signed} - {unsigned} = {signed - unsigned} B (issue 15: <= {SIGNED_COST_LIMIT})")
    assert 1000 < signed - unsigned <= SIGNED_COST_LIMIT  # > 1000: the MAC and the gate are really left out
    names = {"blake2s_compress", "wmr_sig_verify", "wmr_link_auth_check"}
    assert names <= emitted_functions(FIRMWARE / "build" / "stm32f4" / "wmr.elf")
    assert not names & emitted_functions(FIRMWARE / "build" / "stm32f4-unsigned" / "wmr.elf")
    over = _make("stm32f4", "SIGNED_LINK=0", f"FLASH_LIMIT={unsigned - 1}")
    assert over.returncode != 0 and "error: flash use" in over.stdout


def test_a_bad_setting_is_refused() -> None:
    proc = _make("stm32f4", "SIGNED_LINK=2")
    assert proc.returncode != 0 and "SIGNED_LINK must be 0 or 1" in proc.stdout + proc.stderr


@pytest.fixture(scope="module")
def unsigned_native() -> object:
    proc = _make("native", "SIGNED_LINK=0", "SANITIZE=1")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    path = FIRMWARE / "build" / "native-unsigned-san" / "wmr-native"
    assert path.exists()
    return path


def test_the_unsigned_build_answers_as_a_robot_without_a_key(unsigned_native: object) -> None:
    with AppUnderTest("native", binary=unsigned_native) as app:  # type: ignore[arg-type]
        configure_robot(app)
        assert any(isinstance(m, Version) for m in app.request(VersionRequest()))
        app.send(LinkStatusRequest(link_id=1))
        got = app.tick(0, 0).messages + app.inbox
        status = [m for m in got if isinstance(m, LinkStatus)]
        assert status and status[0].key_state == KeyState.NONE and status[0].link_id == 1
        # a signed VERSION_REQUEST: this build cannot check it, so it is dropped and counted
        key = bytes(range(1, 33))
        app.send_raw(wire(sign_frame(key, _body(VersionRequest(), 200), 1, timestamp(1, 5)),
                          VersionRequest.CRC_EXTRA))
        msgs = app.tick(0, 0).messages + app.tick(0, 0).messages
        assert not any(isinstance(m, Version) for m in msgs)
        telemetry = [m for m in msgs if isinstance(m, Telemetry)]
        assert telemetry and telemetry[-1].link_rejected == 1
        # KEY_SET on the debug port: refused, the build has no key to set
        app.hil.send(KeySet(action=KeyAction.SET, key=list(key)))
        nacks = [m for m in app.hil.drain(2.0) if isinstance(m, Nack)]  # answered at once
        assert nacks and nacks[0].acked_msg_id == KeySet.MSG_ID and nacks[0].error == 5  # UNSUPPORTED
