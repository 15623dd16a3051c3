"""A host's side of the signed link (docs/security.md): ask the robot how its link stands
(LINK_STATUS), then sign every message the definition marks signed with the key, this boot's
epoch and a counter above the last one the robot accepted on our link id.

    state = attach_key(link, key)    # key: bytes from load_key, or None without --key

With no key on the robot and none given the link stays unsigned, as before signing; a key on one
side only is a SigningError naming what to do (host-tool exits 2)."""
from __future__ import annotations

from ..errors import WmrError
from ..link import Link
from ..protocol.messages import KeyState, LinkStatus, LinkStatusRequest
from .mac import Signer

HOST_LINK_ID = 1  # host-tool's commands; the provisioning tool signs on its own (provision.py)


class SigningError(WmrError):
    """The host's key and the robot's disagree: one has a key and the other not, or it is used up."""


def attach_key(link: Link, key: bytes | None, link_id: int = HOST_LINK_ID) -> KeyState:
    """Set up link's signer from the robot's LINK_STATUS; returns the robot's key state."""
    status = link.ask(LinkStatusRequest(link_id=link_id), LinkStatus, "LINK_STATUS_REQUEST")
    state = KeyState(status.key_state)
    if state == KeyState.NONE:
        if key is not None:
            raise SigningError("--key: the robot has no link key, so it cannot check signatures: provision "
                               "it first (host-tool keys provision --port DEBUG_PORT --key FILE), or drop --key")
        link.signer = None
        return state
    if key is None:
        raise SigningError("the robot has a link key: it acts only on signed commands, so nothing was sent; "
                           "run with --key FILE (the key provisioned on it)")
    if state == KeyState.LOCKED:
        raise SigningError("the robot's link key has used up its boot counter (65,535 boots): provision a new "
                           "key over the debug port (docs/security.md, rotating keys)")
    link.signer = Signer(key, status.epoch, link_id, status.last_counter).sign
    return state


UNSIGNED_NOTE = ("the link is unsigned: the robot has no link key, so anyone who reaches its link can drive it "
                 "(docs/security.md: host-tool keys new, keys provision)")
