"""Provisioning the link key (docs/security.md): KEY_SET over the robot's debug port (USART2, a
cable; the emulator's port on an emulated robot), never the link: the robot's LINK_STATUS says
which port answered, and the key is sent only to the debug port. The first key may go unsigned;
a robot that has a key takes a new one (or a CLEAR) only signed with the current key. The robot
refuses it unless at rest (IDLE or ESTOP, wheels stopped)."""
from __future__ import annotations

import time
from typing import Iterable, Protocol

from ..errors import WmrError
from ..link import LinkError
from ..protocol import Ack, Message, Nack
from ..protocol.framing import Sign
from ..protocol.messages import ErrorCode, KeyAction, KeySet, KeyState, LinkStatus, LinkStatusRequest, StatusPort
from .mac import Signer

PROVISION_LINK_ID = 2


class ProvisionError(WmrError):
    """The robot refused the key, or could not be asked; the message says why."""


class Requester(Protocol):
    """A port that sends a message (optionally signed) and returns its answer (a `reply` type or the
    ACK/NACK naming it): a Link on a serial debug port, or the emulator's HIL port (PortRequester)."""

    def request(self, msg: Message, reply: Iterable[type[Message]] = (), what: str = "",
                sign: Sign | None = None) -> Message: ...


REFUSALS = {
    ErrorCode.BAD_STATE: "the robot is not at rest (stop it: ESTOP or IDLE with the wheels still)",
    ErrorCode.SIGNATURE_REQUIRED: "the robot has a key: a new one must be signed with it (--old-key FILE)",
    ErrorCode.BAD_SIGNATURE: "the robot refused the signature: --old-key is not its current key",
    ErrorCode.BAD_RANGE: "an all-zero key is refused as a mistake (make one with host-tool keys new)",
}


def provision(port: Requester, new_key: bytes | None, old_key: bytes | None = None,
              link_id: int = PROVISION_LINK_ID) -> KeyState:
    """Set new_key (or clear the key, None) on the robot behind port; returns its state before."""
    try:
        status = port.request(LinkStatusRequest(link_id=link_id), (LinkStatus,), "LINK_STATUS_REQUEST")
    except LinkError as exc:
        if exc.nack_error is not None:
            raise
        raise ProvisionError(f"{exc} -- is this the robot's debug port (USART2, a cable)? A key is provisioned "
                             "there only, never over the link (docs/security.md)") from None
    if not isinstance(status, LinkStatus):
        raise ProvisionError(f"the robot answered LINK_STATUS_REQUEST with {status.NAME}")
    if status.port != StatusPort.DEBUG:  # the key travels in clear: never over the link (the radio)
        raise ProvisionError("this is the robot's link port, not its debug port (USART2, a cable): a key is "
                             "provisioned there only, never over the link, where it would travel in clear "
                             "(docs/security.md); nothing was sent")
    before = KeyState(status.key_state)
    sign = None
    if before != KeyState.NONE:
        if old_key is None:
            raise ProvisionError("the robot has a link key: a new key (rotation) must be signed with it, so "
                                 "give it with --old-key FILE (lost it? docs/security.md says how to revoke)")
        sign = Signer(old_key, status.epoch, link_id, status.last_counter).sign
    msg = KeySet(action=KeyAction.SET if new_key is not None else KeyAction.CLEAR,
                 key=tuple(new_key) if new_key is not None else (0,) * 32)
    try:
        got = port.request(msg, (), "KEY_SET", sign)
    except LinkError as exc:
        if exc.nack_error in REFUSALS:
            raise ProvisionError(f"key not provisioned: {REFUSALS[exc.nack_error]}") from None
        raise
    if not isinstance(got, Ack):
        raise ProvisionError(f"the robot answered KEY_SET with {got.NAME}")
    return before


class PortRequester:
    """`Requester` over a frame port with send(msg, sign) -> seq and receive(timeout) -> messages
    (fil/hil.py FdPort: the emulator's HIL port, while no lockstep tick runs)."""

    def __init__(self, port, timeout: float = 2.0) -> None:  # type: ignore[no-untyped-def]
        self.port, self.timeout = port, timeout

    def request(self, msg: Message, reply: Iterable[type[Message]] = (), what: str = "",
                sign: Sign | None = None) -> Message:
        types = tuple(reply)
        seq = self.port.send(msg, sign)
        deadline = time.monotonic() + self.timeout
        while time.monotonic() < deadline:
            for m in self.port.receive(max(0.0, deadline - time.monotonic())):
                if isinstance(m, (Ack, Nack)) and m.acked_msg_id == msg.MSG_ID and m.acked_seq == seq:
                    if isinstance(m, Nack):
                        raise LinkError(f"robot refused {what or msg.NAME}: {ErrorCode(m.error).name}", m.error)
                    return m
                if types and isinstance(m, types):
                    return m
        raise ProvisionError(f"no answer to {what or msg.NAME} on the emulator's debug port within {self.timeout:g} s")
