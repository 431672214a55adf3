"""The one rule for errors of every ``totter`` command: one ``error: ...`` line, exit 2.

User text (paths, names, values, messages that quote them) is escaped before it reaches a
Rich console, so brackets in it are shown as typed and never taken for markup. The
command group :class:`OneLineErrorGroup` is the boundary every command runs inside: it
applies the rule (:func:`user_errors`) to the errors a command raises, those of Totter's
family and ``OSError`` (and a damaged store), and to Click's usage errors (a bad option
value, a missing argument). Any other error is a bug and keeps its traceback.
:func:`check_number` is the range check every numeric option goes through, and
:func:`stopped_cleanly` ends a command cleanly on Ctrl-C or SIGTERM (the signals
themselves are handled in :mod:`totter.signals`).
"""

from __future__ import annotations

import contextlib
import importlib
import math
import sqlite3
import sys
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

import typer
from rich.console import Console
from rich.markup import escape
from typer.core import TyperGroup

from totter.cli.helpstyle import TidyHelp
from totter.errors import InputError, TotterError
from totter.signals import terminate_as_interrupt

#: Exit status of a user error (as Click's usage errors).
USER_ERROR_EXIT = 2

err = Console(stderr=True, highlight=False, soft_wrap=True)


class UserError(InputError):
    """An error caused by the user's input; shown as one line."""


def plain(value: object) -> str:
    """``value`` as text that a Rich console prints as it is (markup escaped)."""
    return escape(str(value))


def one_line(exc: BaseException | str) -> str:
    """The text of an error on one line (whitespace runs, newlines included, become one space)."""
    if isinstance(exc, str):
        text = exc
    else:
        text = str(exc) or type(exc).__name__
        if isinstance(exc, OSError) and exc.strerror:
            name = f": {exc.filename}" if exc.filename else ""
            text = f"{exc.strerror}{name}"
    return " ".join(text.split())


def print_error(message: BaseException | str) -> None:
    """Print ``error: MESSAGE`` as one line on stderr, the message shown as typed."""
    err.print(f"[red]error:[/red] {plain(one_line(message))}")


def fail(message: BaseException | str) -> typer.Exit:
    """Print the error line and return the ``typer.Exit`` (status 2) to raise."""
    print_error(message)
    return typer.Exit(USER_ERROR_EXIT)


def _expected_errors() -> tuple[type[BaseException], ...]:
    """The errors a command shows as one line: Totter's own family, and the system's.

    Every error Totter raises on purpose is a :class:`~totter.errors.TotterError` (bad
    input an :class:`~totter.errors.InputError`, a ``ValueError`` too; the native
    engine's ``EngineError`` too); an ``OSError`` is the system's word on a file, a
    folder or a connection. Anything else, a bare ``ValueError`` included, is a bug of
    ours and keeps its traceback.
    """
    return (TotterError, OSError)


def boundary_message(exc: BaseException) -> str | None:
    """The ``error:`` line's message for an error that reaches a command's boundary.

    None for an error that is not one of the family (a bug: it keeps its traceback). A
    damaged SQLite file met anywhere in the command (``sqlite3.DatabaseError``) is one
    of them: the store is left as it is. A full disk, a read-only folder or a lock held
    elsewhere is said as such, never as damage.
    """
    if isinstance(exc, sqlite3.DatabaseError):
        from totter.experiments.store import storage_problem

        storage = storage_problem(exc)
        if storage is not None:  # the disk, not the store: full, read-only, locked
            return f"the run's store cannot be written: {storage}"
        return f"the run's store is damaged or unreadable ({one_line(exc)}); it was left as it is"
    if isinstance(exc, _expected_errors()):
        return one_line(exc)
    return None


@contextlib.contextmanager
def user_errors() -> Iterator[None]:
    """Turn expected errors into one ``error:`` line and exit status 2.

    See :func:`boundary_message`; every command runs inside it (:class:`OneLineErrorGroup`).
    """
    try:
        yield
    except Exception as exc:
        message = boundary_message(exc)
        if message is None:
            raise
        raise fail(message) from None


def check_number(
    option: str,
    value: float | None,
    *,
    low: float | None = None,
    high: float | None = None,
    low_open: bool = False,
) -> None:
    """Check a numeric option: finite and within [low, high] (``low_open``: above low).

    ``None`` (an option not given) passes.

    Raises:
        UserError: Naming the option, the range and the value.
    """
    if value is None:
        return
    integer = isinstance(value, int)
    kind = "an integer" if integer else "a finite number"
    lo = "(" if low_open else "["
    what = (
        f"{option} must be {kind} in {lo}{_number(low, '-inf')}, {_number(high, 'inf')}], "
        f"got {_number(value, '')}"
    )
    if not integer and not math.isfinite(value):
        raise UserError(what)
    if low is not None and (value <= low if low_open else value < low):
        raise UserError(what)
    if high is not None and value > high:
        raise UserError(what)


def _number(x: float | None, none: str) -> str:
    """A bound or value as a user typed it (integers in full, floats short)."""
    if x is None:
        return none
    return str(x) if isinstance(x, int) else f"{x:g}"


def check_writable_file(option: str, path: Path) -> None:
    """Check, before any work, that ``path`` can be written as a file.

    A file is created and removed beside it to be sure (permissions alone do not say,
    e.g. for root or on a read-only mount).

    Raises:
        UserError: If it is a folder or another file that is not a regular one (a FIFO,
            a device), its folder is missing or not a folder, or a file cannot be created
            there. A link is checked as the file it points to (writes go through it).
    """
    import tempfile

    from totter.atomic import UnsafeDestinationError, destination

    if path.is_dir():
        raise UserError(f"{option} {path} is a folder, not a file")
    try:
        path = destination(path)
    except (UnsafeDestinationError, OSError) as exc:
        raise UserError(f"{option} {one_line(exc)}") from None
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.exists():
        raise UserError(f"{option} {path}: folder {parent} does not exist")
    if not parent.is_dir():
        raise UserError(f"{option} {path}: {parent} is not a folder")
    try:
        with tempfile.NamedTemporaryFile(dir=parent, prefix=f".{path.name}.", suffix=".probe"):
            pass
    except OSError as exc:
        raise UserError(
            f"{option} {path}: cannot write in {parent} ({exc.strerror or exc})"
        ) from None


def check_writable_dir(option: str, path: Path) -> None:
    """Check, before any work, that ``path`` is (or can be made as) a writable folder.

    A file is created and removed in it, or in its nearest existing parent.

    Raises:
        UserError: If it is a file, or neither it nor its nearest existing parent is a
            folder where a file can be created.
    """
    import tempfile

    here = path
    while not here.exists() and here.parent != here:
        here = here.parent
    if not here.is_dir():
        raise UserError(f"{option} {path}: {here} is not a folder")
    try:
        with tempfile.NamedTemporaryFile(dir=here, prefix=".totter.", suffix=".probe"):
            pass
    except OSError as exc:
        raise UserError(
            f"{option} {path}: cannot write in {here} ({exc.strerror or exc})"
        ) from None


@contextlib.contextmanager
def stopped_cleanly(said: str) -> Iterator[None]:
    """Within the block, Ctrl-C and SIGTERM end the command cleanly.

    The interrupt unwinds the block (so a half-written file's temporary is removed, as
    :func:`totter.atomic.atomic_path` does on any error), then ``interrupted: SAID`` is
    printed and the command exits 130 (Ctrl-C) or 143 (SIGTERM).
    """
    with terminate_as_interrupt() as caught:
        try:
            yield
        except KeyboardInterrupt:
            err.print(f"[yellow]interrupted[/yellow]: {plain(said)}")
            raise typer.Exit(caught.exit_code) from None


class OneLineErrorGroup(TidyHelp, TyperGroup):
    """The ``totter`` group: the boundary every command runs inside, once.

    An error of the family a command raises (:func:`user_errors`) and Click's usage errors
    (bad option values, ...; Typer would draw a panel of several lines) are each one
    ``error:`` line naming the problem (and, for usage, the command's ``--help``), exit
    status 2. A command registered on the app needs nothing more.
    """

    def main(
        self,
        args: Sequence[str] | None = None,
        prog_name: str | None = None,
        complete_var: str | None = None,
        standalone_mode: bool = True,
        **extra: Any,
    ) -> Any:
        """Run the command; format Click's errors as one line when standalone."""
        # Typer's own copy of Click, or Click itself in older Typers.
        click_errors = importlib.import_module(typer.BadParameter.__module__)
        no_args = getattr(click_errors, "NoArgsIsHelpError", ())
        if not standalone_mode:
            with user_errors():
                return super().main(args, prog_name, complete_var, standalone_mode, **extra)
        try:
            with user_errors():
                code = super().main(args, prog_name, complete_var, False, **extra)
        except typer.Exit as exc:  # an error line was printed
            sys.exit(exc.exit_code)
        except no_args as exc:  # the help was printed
            sys.exit(exc.exit_code)
        except click_errors.ClickException as exc:
            ctx = getattr(exc, "ctx", None)
            hint = f" (see: {ctx.command_path} --help)" if ctx is not None else ""
            print_error(f"{exc.format_message().rstrip('.')}{hint}")
            sys.exit(exc.exit_code)
        except typer.Abort:
            print_error("aborted")
            sys.exit(1)
        sys.exit(code if isinstance(code, int) else 0)
