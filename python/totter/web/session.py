"""One play session: a :class:`totter.game.Game` per WebSocket, stepped at 30 Hz.

The page sends key states; a server-side loop steps the game once per update
(1/30 s) with the latest keys and sends the frame back. Every client message is
checked here (size, JSON, types, rate); a bad one gets an error reply and is
otherwise ignored, so neither the session nor the server goes down.

Messages from the page (JSON objects, at most :data:`MAX_MESSAGE_CHARS` characters):
    ``{"type": "keys", "mask": 0-15}``: the keys now held (Q = 8, W = 4, O = 2, P = 1).
    ``{"type": "start"}``: the first click; the game runs from then on.
    ``{"type": "reset"}``: restart from the spawn state (R, or space after the end).

Messages to the page:
    ``{"type": "hello", "session": id, "world": {...}}`` once, then
    ``{"type": "frame", ...}`` whenever the state changed (``end`` holds the distance,
    timer and update of the game's end once it is over: what the game-over panel shows), and
    ``{"type": "error", "error": text}`` for rejected messages (rate-limited).
"""

from __future__ import annotations

import json
import secrets
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from totter.errors import InputError
from totter.game import UPDATES_PER_SECOND, Game

#: Longest message accepted from a page, in characters.
MAX_MESSAGE_CHARS = 4096
#: Messages a page may send per second (sustained) and in one burst.
RATE_PER_SECOND = 120.0
RATE_BURST = 240.0
#: At most this many error replies per second.
ERRORS_PER_SECOND = 2.0
#: Updates run at most at once to catch up after a stall (the game's 0.25 s cap).
MAX_CATCH_UP = 8
#: After a fall the physics runs on (as in the game) for this many updates, then rests.
AFTER_FALL_UPDATES = 5 * UPDATES_PER_SECOND
#: A session stops stepping after this many updates (30 game minutes).
MAX_SESSION_UPDATES = 30 * 60 * UPDATES_PER_SECOND
#: Masks recorded per game (for tests and diagnostics).
MAX_RECORDED = 200_000

_TYPES = ("keys", "start", "reset")


class MessageError(InputError):
    """A client message that was rejected; the text is sent back to the page."""


def parse_message(raw: object) -> dict[str, Any]:
    """Check one client message and return it as a normalised dict.

    Args:
        raw: The WebSocket payload (``str`` for a text frame, ``bytes`` otherwise).

    Returns:
        ``{"type": "keys", "mask": int}``, ``{"type": "start"}`` or ``{"type": "reset"}``.

    Raises:
        MessageError: For anything else, with the reason.
    """
    if not isinstance(raw, str):
        raise MessageError("messages must be JSON text frames")
    if len(raw) > MAX_MESSAGE_CHARS:
        raise MessageError(f"message too long ({len(raw)} > {MAX_MESSAGE_CHARS} characters)")
    try:
        obj = json.loads(raw)
    except (ValueError, RecursionError):
        raise MessageError("message is not valid JSON") from None
    if not isinstance(obj, dict):
        raise MessageError("a message must be a JSON object")
    kind = obj.get("type")
    if not isinstance(kind, str) or kind not in _TYPES:
        raise MessageError(f"unknown message type (valid: {', '.join(_TYPES)})")
    if kind != "keys":
        return {"type": kind}
    mask = obj.get("mask")
    if isinstance(mask, bool) or not isinstance(mask, int):
        raise MessageError("'mask' must be an integer 0-15 (Q=8, W=4, O=2, P=1)")
    if not 0 <= mask <= 15:
        raise MessageError("'mask' must be in 0-15 (Q=8, W=4, O=2, P=1)")
    return {"type": "keys", "mask": mask}


@dataclass
class _Bucket:
    rate: float
    burst: float
    tokens: float = 0.0
    stamp: float = field(default_factory=time.monotonic)

    def __post_init__(self) -> None:
        self.tokens = self.burst

    def take(self, now: float) -> bool:
        self.tokens = min(self.burst, self.tokens + max(0.0, now - self.stamp) * self.rate)
        self.stamp = max(self.stamp, now)
        if self.tokens >= 1.0:
            self.tokens -= 1.0
            return True
        return False


@dataclass(frozen=True)
class GameEvent:
    """A game's end as the server saw it (for tests and logs).

    Attributes:
        kind: ``"fallen"`` or ``"finished"``.
        monotonic: ``time.monotonic()`` when the update that ended the game ran.
        updates: That update's number.
        distance: The displayed distance then.
        game_seconds: The timer then.
    """

    kind: str
    monotonic: float
    updates: int
    distance: float
    game_seconds: float


class PlaySession:
    """The state of one play page: its game, keys, clock and message accounting."""

    def __init__(self) -> None:
        self.id = secrets.token_hex(8)
        self.game = Game()
        self.mask = 0
        self.started = False
        self.resets = 0
        self.applied: list[int] = []
        self.events: list[GameEvent] = []
        self.rejected = 0
        self.accepted = 0
        self._ended_at: int | None = None
        self.end: GameEvent | None = None
        self._rate = _Bucket(RATE_PER_SECOND, RATE_BURST)
        self._errors = _Bucket(ERRORS_PER_SECOND, ERRORS_PER_SECOND)
        self._dirty = True

    # ------------------------------------------------------------ messages

    def handle(self, raw: object, now: float | None = None) -> str | None:
        """Apply one client message.

        Args:
            raw: The payload.
            now: ``time.monotonic()`` (for tests).

        Returns:
            An error text to send back, or None (also None when an error reply is
            suppressed by the error rate limit).
        """
        now = time.monotonic() if now is None else now
        if not self._rate.take(now):
            self.rejected += 1
            return self._error("too many messages; slow down", now)
        try:
            msg = parse_message(raw)
        except MessageError as exc:
            self.rejected += 1
            return self._error(str(exc), now)
        self.accepted += 1
        if msg["type"] == "keys":
            if msg["mask"] != self.mask:
                self.mask = msg["mask"]
                self._dirty = True  # the page shows the keys held
        elif msg["type"] == "start":
            if not self.started:
                self.started = True
                self._dirty = True
        else:
            self.reset()
        return None

    def _error(self, text: str, now: float) -> str | None:
        return text if self._errors.take(now) else None

    # ------------------------------------------------------------ game

    def reset(self) -> None:
        """Back to spawn; the game runs at once if it had been started (as after R)."""
        self.game.reset()
        self.applied = []
        self._ended_at = None
        self.end = None
        self.resets += 1
        self._dirty = True

    @property
    def stepping(self) -> bool:
        """Whether the next tick runs an update."""
        if not self.started or self.game.updates >= MAX_SESSION_UPDATES:
            return False
        if self.game.finished:  # the game pauses on a finish
            return False
        return not (
            self._ended_at is not None and self.game.updates - self._ended_at >= AFTER_FALL_UPDATES
        )

    def tick(self, n: int = 1) -> None:
        """Run up to ``n`` updates with the current keys."""
        for _ in range(max(0, min(n, MAX_CATCH_UP))):
            if not self.stepping:
                return
            was_ended = self.game.ended
            self.game.step(self.mask)
            if len(self.applied) < MAX_RECORDED:
                self.applied.append(self.mask)
            self._dirty = True
            if self.game.ended and not was_ended:
                self._ended_at = self.game.updates
                self.end = GameEvent(
                    kind="finished" if self.game.finished else "fallen",
                    monotonic=time.monotonic(),
                    updates=self.game.updates,
                    distance=self.game.distance,
                    game_seconds=self.game.game_seconds,
                )
                self.events.append(self.end)

    def frame(self) -> dict[str, Any] | None:
        """The frame to send if anything changed since the last one, else None."""
        if not self._dirty:
            return None
        self._dirty = False
        g = self.game
        b = np.round(g.bodies[:, :3], 4).tolist()
        (bx, by, ba), (tx, ty, ta) = g.hurdle[:, :3].tolist()
        return {
            "type": "frame",
            "u": g.updates,
            "b": b,
            "h": [[bx, by, ba], [tx, ty, ta]],
            "cam": g.camera_x,
            "d": g.distance,
            "t": round(g.game_seconds, 4),
            "s": g.status,
            "started": self.started,
            "mask": self.mask,
            "resets": self.resets,
            "end": None
            if self.end is None
            else {
                "d": self.end.distance,
                "t": round(self.end.game_seconds, 4),
                "u": self.end.updates,
            },
        }
