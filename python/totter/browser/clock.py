"""When a QWOP page runs its game updates under a paused browser clock.

The real game runs on a fixed-timestep loop (the game spec, shared/spec/qwop.md,
section 3): every animation frame adds the time since the previous frame, measured as
``performance.now() / 1000`` and capped at 0.25 s, to an overflow; while the overflow is
at least the frame time (1/30 s) it runs one game update and subtracts the frame time.
Under Playwright's fake clock, animation frames run only when the clock is advanced, at
whole multiples of 16 ms of fake time (a frame asked for at time ``t`` runs at
``t + 16 - t % 16``). Both rules are deterministic, so the update times can be
predicted exactly, in the same float64 arithmetic the page uses, and each key change
placed between two updates. :class:`UpdateTimes` does that for a loop that started at a
known fake time; :class:`LoopWindow` for one whose state is known only from what the
canvas has shown (one frame that ran an update pins it down to within a frame). Nothing
here reads the page.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass

from totter.errors import TotterError
from totter.units import UPDATES_PER_SECOND

#: Fake milliseconds between two animation frames under Playwright's clock.
FRAME_MS = 16
#: The game's fixed update time, in seconds (its ``frame_time``).
UPDATE_TIME = 1.0 / UPDATES_PER_SECOND
#: The loop's cap on one frame's time, in seconds.
MAX_FRAME_TIME = 0.25


def next_frame_ms(now_ms: float) -> float:
    """The fake time of the first animation frame asked for at ``now_ms``."""
    return now_ms + (FRAME_MS - now_ms % FRAME_MS)


@dataclass
class FixedStepLoop:
    """The page's loop state, advanced frame by frame in the page's own arithmetic.

    Attributes:
        last: ``performance.now() / 1000`` at the previous frame (at first: when the
            loop started).
        overflow: Time not yet spent on updates, in seconds.
    """

    last: float
    overflow: float = 0.0

    @classmethod
    def started_at(cls, now_ms: float) -> FixedStepLoop:
        """A loop that started at fake time ``now_ms`` with nothing to catch up."""
        return cls(last=now_ms / 1000)

    def frame(self, now_ms: float) -> int:
        """Run one animation frame at fake time ``now_ms``; return the updates it ran."""
        now = now_ms / 1000
        delta = now - self.last
        self.last = now
        if delta > MAX_FRAME_TIME:
            delta = MAX_FRAME_TIME
        self.overflow += delta
        updates = 0
        while self.overflow >= UPDATE_TIME:
            updates += 1
            self.overflow -= UPDATE_TIME
        return updates


@dataclass
class UpdateTimes:
    """The fake times of a page's animation frames and of its game updates.

    Args:
        loop_start_ms: Fake time at which the page's loop started (its first
            ``performance.now()``, and the time its first frame was asked for).
    """

    loop_start_ms: float

    def frames(self) -> Iterator[tuple[float, int]]:
        """Every animation frame from the loop's start: ``(fake ms, updates it runs)``."""
        loop = FixedStepLoop.started_at(self.loop_start_ms)
        t = next_frame_ms(self.loop_start_ms)
        while True:
            yield t, loop.frame(t)
            t = next_frame_ms(t)


class LoopMismatchError(TotterError, RuntimeError):
    """What the page showed fits no start of QWOP's loop."""


@dataclass
class LoopWindow:
    """What is known of the page's loop: its overflow, within a window, at a frame.

    Where the page's loop began is not known, but one observation pins its state down
    to within a frame: a frame that ran an update, 16 ms after the frame before it,
    leaves an overflow of at least 0 and under 16 ms. From there every frame's updates
    follow for the whole window at once, wherever a frame falls (the clock may jump:
    one frame then runs several updates), and frames the window cannot tell about are
    looked at (:meth:`observe`), which narrows it. Times are chosen so that every
    overflow in the window gives the same updates, with a margin.

    Attributes:
        now_ms: Fake time of the last frame.
        low: Smallest overflow the loop may have had after it, in seconds.
        high: Largest (exclusive).
    """

    now_ms: float
    low: float
    high: float

    #: Seconds by which the window is widened when a time is chosen (float safety).
    MARGIN = 0.001

    @classmethod
    def after_update_frame(cls, t_ms: float) -> LoopWindow:
        """The window after a frame at ``t_ms``, 16 ms after the last, that ran an update."""
        return cls(now_ms=t_ms, low=0.0, high=FRAME_MS / 1000)

    @property
    def width(self) -> float:
        """How wide the window is, in seconds."""
        return self.high - self.low

    def next_frame(self) -> float:
        """The fake time of the next animation frame if the clock runs on."""
        return next_frame_ms(self.now_ms)

    def _delta(self, t_ms: float) -> float:
        return min((t_ms - self.now_ms) / 1000, MAX_FRAME_TIME)

    def updates_at(self, t_ms: float, margin: float = 0.0) -> int | None:
        """The updates a frame at ``t_ms`` runs, if the same for the whole window."""
        d = self._delta(t_ms)
        lo = math.floor((self.low - margin + d) / UPDATE_TIME)
        hi = math.floor((self.high + margin - 1e-12 + d) / UPDATE_TIME)
        return lo if lo == hi and lo >= 0 else None

    def frame(self, t_ms: float) -> int:
        """Run a frame at ``t_ms``; its updates.

        Raises:
            LoopMismatchError: When the window does not say how many it runs.
        """
        n = self.updates_at(t_ms)
        if n is None:
            raise LoopMismatchError(
                f"the page's loop may run one update or another at {t_ms:.0f} ms"
            )
        self._shift(t_ms, n)
        return n

    def observe(self, t_ms: float, n: int) -> None:
        """Run a frame at ``t_ms`` that was seen to run ``n`` updates; narrows the window.

        Raises:
            LoopMismatchError: When no state in the window runs ``n`` updates there.
        """
        d = self._delta(t_ms)
        low = max(self.low, n * UPDATE_TIME - d)
        high = min(self.high, (n + 1) * UPDATE_TIME - d)
        if low >= high:
            raise LoopMismatchError(
                f"the page ran {n} updates at {t_ms:.0f} ms, which no state of QWOP's loop "
                "(animation frames, an overflow on performance.now(), 1/30 s updates) gives"
            )
        self.low, self.high = low, high
        self._shift(t_ms, n)

    def _shift(self, t_ms: float, n: int) -> None:
        d = self._delta(t_ms) - n * UPDATE_TIME
        self.low += d
        self.high += d
        self.now_ms = t_ms

    def jump_for_updates(self, n: int) -> float | None:
        """A whole fake millisecond at which one frame runs exactly ``n`` updates.

        The clock jumps there at once (``page.clock.fast_forward``: the frames on the
        way do not run, the next one runs once, late), so the page draws one frame for
        ``n`` updates instead of about two an update; the updates are the same. The time
        works for the whole window widened by :attr:`MARGIN` on each side.

        Returns:
            The time, or None where no time works (``n`` above the loop's 0.25 s cap,
            or a window more than an update wide).
        """
        start = math.ceil(self.next_frame())
        for t in range(start, start + int(MAX_FRAME_TIME * 1000) + 1):
            if self.updates_at(t, self.MARGIN) == n:
                return float(t)
        return None
