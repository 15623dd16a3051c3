"""Refuse a peer that speaks another protocol (VERSION carries the definition's hash)."""

from __future__ import annotations

from .errors import ProtocolError
from .messages import DEFINITION_HASH, PROTOCOL_VERSION, Version


def check_version(reply: Version) -> None:
    """Raise ProtocolError with a plain explanation unless the peer's protocol matches ours."""
    if not isinstance(reply, Version):
        raise ProtocolError(f"expected a VERSION message, got {type(reply).__name__}")
    if reply.protocol_version == PROTOCOL_VERSION and reply.definition_hash == DEFINITION_HASH:
        return
    build = reply.build_id or "(no build id)"
    raise ProtocolError(
        f"protocol mismatch: firmware {build} speaks wmr protocol v{reply.protocol_version} "
        f"(definition hash 0x{reply.definition_hash:08X}), this host speaks v{PROTOCOL_VERSION} "
        f"(0x{DEFINITION_HASH:08X}); rebuild the firmware and the host from the same "
        "protocol/wmr.toml (tools/protogen.py) before connecting"
    )


def our_version(build_id: str = "host") -> Version:
    """The VERSION this side would send."""
    return Version(protocol_version=PROTOCOL_VERSION, definition_hash=DEFINITION_HASH,
                   build_id=build_id)
