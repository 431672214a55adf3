"""The one family of Totter's own errors.

Every error Totter raises on purpose for the person using it is a :class:`TotterError`,
and also the built-in kind it always was (a bad setting is still a ``ValueError``, a
damaged store still a ``RuntimeError``), so ``except ValueError`` keeps working. What is
raised bare means a bug: a ``TypeError`` for a value of the wrong type handed to a Python
function, or an internal check that fails (``tests/test_errors.py`` lists the few bare
raises left and lets the list only shrink). Three branches say what an error of the
family means for the person who sees it:

- :class:`InputError`: bad input that the user can fix (a setting, a file, a request);
- :class:`MissingDependencyError`: an optional package or program is not installed;
- :class:`TotterError` itself, for the rest: a run that could not be carried out (a
  browser that went away, a worker that disagrees, a damaged store).

The command line shows each of them, and an ``OSError``, as one ``error:`` line and exit
status 2 (``totter.cli.errors``); any other error keeps its traceback.
"""

from __future__ import annotations


class TotterError(Exception):
    """Base of every error Totter raises on purpose."""


class InputError(TotterError, ValueError):
    """Bad input that the user can fix: the message says what and where."""


class MissingDependencyError(TotterError):
    """An optional package or program is not installed: the message says which."""
