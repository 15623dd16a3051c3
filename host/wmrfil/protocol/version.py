"""Refuse a peer that speaks another protocol (VERSION carries the definition's hash)."""

from __future__ import annotations

from .errors import ProtocolError
from .messages import DEFINITION_HASH, PROTOCOL_VERSION, Version


# What each protocol version changed on the wire, for the message a mismatched peer gets.
VERSION_CHANGES = {2: "v2 added signed frames, a 13-byte trailer: docs/security.md"}


def check_version(reply: Version) -> None:
    """Raise ProtocolError with a plain explanation unless the peer's protocol matches ours."""
    if not isinstance(reply, Version):
        raise ProtocolError(f"expected a VERSION message, got {type(reply).__name__}")
    if reply.protocol_version == PROTOCOL_VERSION and reply.definition_hash == DEFINITION_HASH:
        return
    build = reply.build_id or "(no build id)"
    lo, hi = sorted((reply.protocol_version, PROTOCOL_VERSION))
    changes = "; ".join(VERSION_CHANGES[v] for v in range(lo + 1, hi + 1) if v in VERSION_CHANGES)
    raise ProtocolError(
        f"protocol mismatch: firmware {build} speaks wmr protocol v{reply.protocol_version} "
        f"(definition hash 0x{reply.definition_hash:08X}), this host speaks v{PROTOCOL_VERSION} "
        f"(0x{DEFINITION_HASH:08X}){f' ({changes})' if changes else ''}; rebuild the firmware and the host "
        "from the same protocol/wmr.toml (tools/protogen.py) before connecting"
    )


def our_version(build_id: str = "host") -> Version:
    """The VERSION this side would send."""
    return Version(protocol_version=PROTOCOL_VERSION, definition_hash=DEFINITION_HASH,
                   build_id=build_id)
