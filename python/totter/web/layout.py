"""Sessions of the ``/qwop-layout`` test page: the page's own loop drives the game.

The real QWOP page runs its game updates from its own fixed-timestep loop (see
:mod:`totter.browser.clock`), so a paused browser clock can play it update by update.
The test page has the same loop; each of its updates is one request here
(``POST /api/layout/{id}/update`` with the keys held and whether the first click has
come), answered with the frame to draw. As in the game, the updates that run after the
runner appears and before the first click step nothing: they only add to the head's
torque, so the game starts as ``Game(pre_click_updates=N)``; and the frame of the first
world step shows the camera where it was before the click (the real page's camera
first moves at the second).

A session is dropped after :data:`IDLE_SECONDS` without a request, and at most
:data:`MAX_LAYOUT_SESSIONS` live at once.
"""

from __future__ import annotations

import json
import secrets
import time
from collections.abc import Iterator
from typing import Any

from totter.errors import InputError
from totter.game import Game
from totter.web.session import PlaySession

#: Test-page sessions kept at once; a new one beyond this drops the least recently used.
MAX_LAYOUT_SESSIONS = 32
#: A session unused for this long is dropped.
IDLE_SECONDS = 600.0
#: Largest update request body, in bytes.
MAX_UPDATE_BYTES = 256
#: Longest simulated asset loading (``/api/layout?load=MS``), in milliseconds.
MAX_LOAD_MS = 60_000


class LayoutError(InputError):
    """A bad update request; the text says why."""


def parse_update(body: bytes) -> tuple[int, bool]:
    """The keys and the click flag of one update request.

    Args:
        body: The request body: ``{"mask": 0-15, "clicked": bool}``.

    Raises:
        LayoutError: For anything else.
    """
    if len(body) > MAX_UPDATE_BYTES:
        raise LayoutError(f"an update request is at most {MAX_UPDATE_BYTES} bytes")
    try:
        obj = json.loads(body.decode("utf-8"))
    except (UnicodeDecodeError, ValueError, RecursionError):
        raise LayoutError("an update request must be a JSON object") from None
    if not isinstance(obj, dict):
        raise LayoutError("an update request must be a JSON object")
    mask, clicked = obj.get("mask"), obj.get("clicked")
    if isinstance(mask, bool) or not isinstance(mask, int) or not 0 <= mask <= 15:
        raise LayoutError("'mask' must be an integer 0-15 (Q=8, W=4, O=2, P=1)")
    if not isinstance(clicked, bool):
        raise LayoutError("'clicked' must be true or false")
    return mask, clicked


class LayoutSession(PlaySession):
    """A play session stepped by the page's updates instead of the server's clock.

    Attributes:
        pre_click_updates: Updates that ran before the first click.
        page_updates: Every update the page ran since the runner appeared.
    """

    def __init__(self) -> None:
        super().__init__()
        self.pre_click_updates = 0
        self.page_updates = 0
        self._camera_before = self.game.camera_x
        self.touched = time.monotonic()

    def update(self, mask: int, clicked: bool) -> dict[str, Any]:
        """One update of the page's loop; returns the frame it leaves.

        Args:
            mask: The keys held (Q = 8, W = 4, O = 2, P = 1).
            clicked: Whether the page's first click has come.
        """
        self.touched = time.monotonic()
        self.page_updates += 1
        self.mask = mask
        if not self.started:
            if not clicked:
                self.pre_click_updates += 1
                self._dirty = True
                return self.layout_frame()
            self.started = True
            self.game = Game(pre_click_updates=self.pre_click_updates)
        self._camera_before = self.game.camera_x
        self.tick(1)
        return self.layout_frame()

    def reset(self) -> None:
        """Back to spawn (space after the end); the picture's camera with it."""
        super().reset()
        self._camera_before = self.game.camera_x

    def layout_frame(self) -> dict[str, Any]:
        """The frame now, with the counts the tests read."""
        self._dirty = True
        frame = self.frame()
        assert frame is not None
        frame["pre"] = self.pre_click_updates
        frame["page_updates"] = self.page_updates
        if self.started:
            # As in the real page, an update's picture shows the camera where it stood
            # after the update before: it stays where it was for the first world step
            # and jumps to the torso at the second (the physics does not depend on it).
            frame["cam"] = self._camera_before
        return frame


class LayoutSessions:
    """The live test-page sessions, least recently used first."""

    def __init__(self) -> None:
        self._sessions: dict[str, LayoutSession] = {}

    def __len__(self) -> int:
        return len(self._sessions)

    def __iter__(self) -> Iterator[LayoutSession]:
        """The live sessions, least recently used first."""
        return iter(list(self._sessions.values()))

    def new(self) -> LayoutSession:
        """A new session (dropping idle ones, and the oldest when full)."""
        self._expire()
        while len(self._sessions) >= MAX_LAYOUT_SESSIONS:
            self._sessions.pop(next(iter(self._sessions)))
        session = LayoutSession()
        session.id = secrets.token_hex(8)
        self._sessions[session.id] = session
        return session

    def get(self, ident: str) -> LayoutSession | None:
        """The session ``ident``, marked as just used, or None."""
        self._expire()
        session = self._sessions.pop(ident, None)
        if session is not None:
            self._sessions[ident] = session  # to the back: most recently used
        return session

    def _expire(self) -> None:
        now = time.monotonic()
        for ident in [i for i, s in self._sessions.items() if now - s.touched > IDLE_SECONDS]:
            del self._sessions[ident]
