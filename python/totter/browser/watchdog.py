"""A deadline on everything a player asks of its browser.

Playwright's calls wait for the page: a page whose click handler never returns (or a
browser that stops answering) would keep ``mouse.click`` or ``clock.run_for`` waiting
for ever. Each player's Chromium is launched with a switch that names it
(:func:`marker_switch`); a :class:`Watchdog` armed around a play kills that Chromium
when the play's deadline passes, so the waiting call fails at once and the play ends as
an error run, never a hang.
"""

from __future__ import annotations

import contextlib
import os
import signal
import threading
import uuid
from collections.abc import Iterator
from pathlib import Path

#: The command-line switch that names a player's Chromium (Chromium ignores it).
MARKER = "--totter-player="


def new_marker() -> str:
    """A fresh name for one player's Chromium."""
    return uuid.uuid4().hex


def marker_switch(marker: str) -> str:
    """The switch to pass to Chromium to name it ``marker``."""
    return MARKER + marker


def marked_processes(marker: str) -> list[int]:
    """The process ids whose command line carries ``marker`` (Linux ``/proc``)."""
    needle = marker_switch(marker).encode()
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        with contextlib.suppress(OSError):
            if needle in (entry / "cmdline").read_bytes():
                found.append(int(entry.name))
    return found


def kill_marked(marker: str) -> int:
    """Kill the browser named ``marker`` (its children end with it); how many were killed."""
    killed = 0
    for pid in marked_processes(marker):
        with contextlib.suppress(OSError):
            os.kill(pid, signal.SIGKILL)
            killed += 1
    return killed


class Watchdog:
    """Kills one player's Chromium if a play outlasts its deadline.

    Args:
        marker: The name the Chromium was launched with.
    """

    def __init__(self, marker: str) -> None:
        self.marker = marker
        self.fired = False
        self._timer: threading.Timer | None = None

    @contextlib.contextmanager
    def armed(self, seconds: float) -> Iterator[Watchdog]:
        """Within the block, the browser is killed ``seconds`` after it began."""
        self.fired = False
        self._timer = threading.Timer(seconds, self._fire)
        self._timer.daemon = True
        self._timer.start()
        try:
            yield self
        finally:
            self._timer.cancel()
            self._timer = None

    def _fire(self) -> None:
        self.fired = True
        kill_marked(self.marker)
