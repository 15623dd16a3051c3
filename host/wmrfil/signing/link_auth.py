"""The robot's gate on received frames once a key is set, the Python twin of
firmware/crypto/wmr_link_auth.h (the same results, counts and notice rate limit)."""
from __future__ import annotations

import enum
from dataclasses import dataclass, field

from ..protocol.messages import KeyState
from .key_block import KeyBlock
from .mac import Verdict, Verifier

NOTICE_MS = 1000
U32_MAX = 0xFFFFFFFF


class AuthResult(enum.IntEnum):
    """wmr_auth_result_t, value for value."""
    PASS = 0
    DROP_UNSIGNED = 1
    DROP_BAD = 2
    DROP_REPLAY = 3
    DROP_LOCKED = 4


class ProvisionResult(enum.IntEnum):
    """wmr_provision_result_t, value for value."""
    DONE = 0
    MOVING = 1
    UNSIGNED = 2
    WEAK_KEY = 3


@dataclass
class LinkAuth:
    block: KeyBlock
    fresh_epoch: bool
    counts: dict[AuthResult, int] = field(default_factory=lambda: {r: 0 for r in AuthResult if r != AuthResult.PASS})
    _verifier: Verifier | None = None
    _notice_armed: bool = True
    _last_notice_ms: int = 0

    def __post_init__(self) -> None:
        if self.block.key is not None:
            self._verifier = Verifier(self.block.key, self.block.epoch)

    @property
    def locked(self) -> bool:
        return self.block.key is not None and not self.fresh_epoch

    def _drop(self, result: AuthResult) -> AuthResult:
        self.counts[result] = min(self.counts[result] + 1, U32_MAX)
        return result

    def check(self, must_be_signed: bool, raw: bytes, trailer: bytes | None) -> AuthResult:
        if self._verifier is None:
            return self._drop(AuthResult.DROP_BAD) if trailer is not None else AuthResult.PASS
        if trailer is None:
            return self._drop(AuthResult.DROP_UNSIGNED) if must_be_signed else AuthResult.PASS
        if self.locked:
            return self._drop(AuthResult.DROP_LOCKED)
        verdict = self._verifier.verify(raw, trailer)
        if verdict == Verdict.ACCEPTED:
            return AuthResult.PASS
        if verdict in (Verdict.OLD_EPOCH, Verdict.REPLAYED):
            return self._drop(AuthResult.DROP_REPLAY)
        return self._drop(AuthResult.DROP_BAD)

    def notice(self, now_ms: int) -> bool:
        if not self._notice_armed and (now_ms - self._last_notice_ms) % (1 << 32) < NOTICE_MS:
            return False
        self._notice_armed = False
        self._last_notice_ms = now_ms % (1 << 32)
        return True

    def provision(self, new_key: bytes | None, at_rest: bool, signed_ok: bool) -> ProvisionResult:
        """Set (or, with None, clear) the key: at rest only; signed with the current key when one is set.
        On DONE, self.block is what the robot stores (the new key at epoch 0)."""
        if not at_rest:
            return ProvisionResult.MOVING
        if self.block.key is not None and not signed_ok:
            return ProvisionResult.UNSIGNED
        if new_key is not None and not any(new_key):
            return ProvisionResult.WEAK_KEY
        self.block, self.fresh_epoch = KeyBlock(new_key, 0), True
        self._verifier = Verifier(new_key, 0) if new_key is not None else None
        self._notice_armed = True
        return ProvisionResult.DONE

    def key_state(self) -> KeyState:
        """LINK_STATUS.key_state (link_gate.c key_state)."""
        if self.block.key is None:
            return KeyState.NONE
        return KeyState.LOCKED if self.locked else KeyState.SET

    def last_counter(self, link_id: int) -> int:
        """The last counter accepted on link_id this boot (wmr_sig_last_counter; 0: none)."""
        return self._verifier.links.get(link_id, 0) if self._verifier is not None else 0

    def dropped(self) -> int:
        return min(sum(self.counts.values()), U32_MAX)
