"""The robot's gate on received frames once a key is set, the Python twin of
firmware/crypto/wmr_link_auth.h (the same results, counts and notice rate limit)."""
from __future__ import annotations

import enum
from dataclasses import dataclass, field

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

    def dropped(self) -> int:
        return min(sum(self.counts.values()), U32_MAX)
