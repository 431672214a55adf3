"""Several pages at once: one player (its own Playwright and Chromium) per thread.

Playwright's sync API is not thread-safe, so each seat of a :class:`PagePool` is a
thread that makes, uses and closes its own :class:`~totter.browser.interface.BrowserPlayer`.
Jobs are numbered; their results come back in job order whatever the order the pages
finish in, so a batch played on K pages gives what it gives on one.
"""

from __future__ import annotations

import contextlib
import queue
import threading
from collections.abc import Callable, Sequence
from typing import Any, Generic, TypeVar

from totter.closing import Closing

T = TypeVar("T")


class Seat:
    """One page's player, made in its own thread when first asked for."""

    def __init__(self, make_player: Callable[[], Any]) -> None:
        self._make = make_player
        self._player: Any = None

    def player(self) -> Any:
        """The seat's open player (made and opened on first use)."""
        if self._player is None:
            player = self._make()
            player.open()
            self._player = player
        return self._player

    def restart(self) -> None:
        """Close the player, so that the next job starts a fresh browser."""
        if self._player is not None:
            try:
                self._player.close()
            finally:
                self._player = None


class PagePool(Closing, Generic[T]):
    """Play numbered jobs on ``pages`` players at once.

    Args:
        make_player: Makes one (unopened) player; called in the seat's own thread.
        pages: How many players play at once.
    """

    def __init__(self, make_player: Callable[[], Any], pages: int) -> None:
        if isinstance(pages, bool) or not isinstance(pages, int) or pages < 1:
            raise ValueError(f"pages must be a positive integer, got {pages!r}")
        self.pages = pages
        self._make = make_player
        self._jobs: queue.Queue[tuple[int, Callable[[Seat], Any]] | None] = queue.Queue()
        self._done: queue.Queue[tuple[int, Any, BaseException | None]] = queue.Queue()
        self._threads: list[threading.Thread] = []

    def _open(self) -> PagePool[T]:
        if not self._threads:
            for k in range(self.pages):
                t = threading.Thread(target=self._seat, name=f"totter-page-{k}", daemon=True)
                t.start()
                self._threads.append(t)
        return self

    def _seat(self) -> None:
        seat = Seat(self._make)
        try:
            while (job := self._jobs.get()) is not None:
                index, work = job
                try:
                    self._done.put((index, work(seat), None))
                except BaseException as exc:  # handed to the caller's thread
                    self._done.put((index, None, exc))
        finally:
            with contextlib.suppress(Exception):  # a browser that went away
                seat.restart()

    def run(
        self,
        jobs: Sequence[Callable[[Seat], T]],
        on_result: Callable[[int, T], None] | None = None,
    ) -> list[T]:
        """Run every job on the seats; the results in job order.

        ``on_result`` is called in job order as soon as a job and all before it are done
        (in the caller's thread). A job that raises stops the batch: the jobs after it
        that have not started are not run, and the error is raised here.
        """
        self._open()
        results: dict[int, T] = {}
        errors: dict[int, BaseException] = {}
        sent = reported = 0

        def send() -> None:
            nonlocal sent
            self._jobs.put((sent, jobs[sent]))
            sent += 1

        while sent < min(self.pages, len(jobs)):
            send()
        while len(results) + len(errors) < sent:
            index, value, exc = self._done.get()
            if exc is not None:
                errors[index] = exc
            else:
                results[index] = value
            if not errors and sent < len(jobs):
                send()
            while reported in results:
                if on_result is not None:
                    on_result(reported, results[reported])
                reported += 1
        if errors:
            raise errors[min(errors)]
        return [results[i] for i in range(len(jobs))]

    def close(self) -> None:
        """Close every seat's player and end the threads."""
        for _ in self._threads:
            self._jobs.put(None)
        for t in self._threads:
            t.join(timeout=60)
        self._threads.clear()
