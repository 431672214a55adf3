"""Ctrl-C and SIGTERM: the one place where Totter's commands and searches handle them.

A command stops on SIGTERM as on Ctrl-C (:func:`terminate_as_interrupt`: the handler
raises :class:`Terminated`, a ``KeyboardInterrupt``), and exits 143 or 130 as a shell
reports a death by that signal (:attr:`StopSignal.exit_code`). A search stops only at a
step boundary (:func:`stop_at_step_boundaries`): the first signal asks, a second one
stops at once. Only the main thread can set signal handlers; elsewhere both do nothing.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any

#: The signals that stop a command or a search.
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised as an interrupt so that what Ctrl-C does happens."""


def exit_code(terminated: bool) -> int:
    """A stopped command's status: 143 after SIGTERM, 130 after Ctrl-C (128 + signal)."""
    return 128 + (signal.SIGTERM if terminated else signal.SIGINT)


@contextlib.contextmanager
def _handling(signals: tuple[int, ...], handler: Callable[[int, Any], None]) -> Iterator[bool]:
    """Within the block, ``handler`` handles ``signals``; yields whether it could be set."""
    if threading.current_thread() is not threading.main_thread():
        yield False
        return
    previous = {sig: signal.signal(sig, handler) for sig in signals}
    try:
        yield True
    finally:
        for sig, old in previous.items():
            signal.signal(sig, old)


@dataclass
class StopSignal:
    """What stopped a command within :func:`terminate_as_interrupt`."""

    terminated: bool = False

    @property
    def exit_code(self) -> int:
        """The status of a stopped command: 143 after SIGTERM, 130 after Ctrl-C."""
        return exit_code(self.terminated)


@contextlib.contextmanager
def terminate_as_interrupt() -> Iterator[StopSignal]:
    """Within the block, SIGTERM stops the command as Ctrl-C does.

    The handler raises :class:`Terminated`, a ``KeyboardInterrupt``, so what Ctrl-C
    already does happens: a run finishes the evaluations in flight, stores them and says
    how to resume.
    """
    caught = StopSignal()

    def on_term(signum: int, frame: Any) -> None:
        caught.terminated = True
        raise Terminated

    with _handling((signal.SIGTERM,), on_term):
        yield caught


class StopRequest:
    """Ctrl-C and SIGTERM during a search, as its signal handlers saw them.

    The first one only asks the search to stop: the step in flight (native batches
    included) runs to its end, so that the checkpoint holds whole steps and the updates
    they played, and a resumed search replays exactly the steps an uninterrupted one
    takes. A second one stops at once (``torn``): the last checkpoint then stands, as
    after ``kill -9``.
    """

    def __init__(self) -> None:
        self.signum: int | None = None
        self.torn = False

    def handler(self, signum: int, frame: object) -> None:
        """The signal handler: ask first, stop at once the second time."""
        if self.signum is None:
            self.signum = signum
            return
        self.torn = True
        exc = self.error(signum)
        exc.torn = True  # type: ignore[attr-defined]  (read by the command line)
        raise exc

    def error(self, signum: int | None = None) -> KeyboardInterrupt:
        """The exception that ends the search for the signal ``signum`` (or the first)."""
        signum = self.signum if signum is None else signum
        return Terminated() if signum == signal.SIGTERM else KeyboardInterrupt()

    def check(self) -> None:
        """Raise the stop at a step boundary, if one was asked for."""
        if self.signum is not None:
            raise self.error()


@contextlib.contextmanager
def stop_at_step_boundaries() -> Iterator[StopRequest]:
    """Ctrl-C and SIGTERM stop a search after the step in flight (see :class:`StopRequest`)."""
    request = StopRequest()
    with _handling(STOP_SIGNALS, request.handler):
        yield request
