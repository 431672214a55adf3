"""How ``totter --help`` shows options: defaults one way, no type on flags.

Typer prints ``[default: X]`` after options with a concrete default, while options whose
default is worked out later can only say it in their text, and it prints ``<bool>`` beside
every flag. Every Totter command and group goes through :class:`TidyHelp` instead: a
default is always "(default: X)" at the end of the help text, and a flag shows no type.
"""

from __future__ import annotations

from typing import Any

from rich.markup import escape
from typer.core import TyperCommand, TyperGroup


def _default_text(param: Any) -> str | None:
    """An option's default as its help shows it, or None when nothing is worth showing."""
    if isinstance(param.show_default, str):
        return param.show_default
    if not param.show_default or param.default is None or callable(param.default):
        return None
    if getattr(param, "is_flag", False):
        if not getattr(param, "secondary_opts", None):
            return None  # a plain flag is off unless given
        return (param.opts if param.default else param.secondary_opts)[0]
    if isinstance(param.default, (list, tuple)):
        return ", ".join(str(x) for x in param.default) if param.default else None
    return str(param.default)


def tidy_help(param: Any) -> None:
    """Show ``param`` in help as every Totter option is: "(default: X)", no type on flags.

    Typer would print ``[default: X]`` after some options while the text of others says
    "(X)" or "(default: X)", and ``<bool>`` beside every flag: here a default is always
    "(default: X)" at the end of the help text, and a flag shows no type.
    """
    if getattr(param, "_totter_tidy", False) or getattr(param, "param_type_name", "") != "option":
        return
    param._totter_tidy = True
    if getattr(param, "is_flag", False):
        param.metavar = ""
    text = _default_text(param)
    param.show_default = False
    helptext = (param.help or "").rstrip()
    if text is None or "(default" in helptext:
        return
    stem = helptext[:-1] if helptext.endswith(".") else helptext
    param.help = f"{stem} (default: {escape(text)})."


class TidyHelp:
    """A command mixin: its options' help goes through :func:`tidy_help`."""

    def get_params(self, ctx: Any) -> list[Any]:
        """The command's parameters (its ``--help`` included), help tidied."""
        params = super().get_params(ctx)  # type: ignore[misc]
        for param in params:
            tidy_help(param)
        return params


class TotterCommand(TidyHelp, TyperCommand):
    """Every ``totter`` command: Typer's, with Totter's help style."""


class TotterGroup(TidyHelp, TyperGroup):
    """A ``totter`` command group (``experiment``): Typer's, with Totter's help style."""
