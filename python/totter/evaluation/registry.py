"""The evaluator kinds a trial can name, each registered by entry point.

As Gymnasium registers its environments, an evaluator kind is a name and the
``"module:name"`` strings of what it is made of (its factory, its settings class, its
requirement), resolved only when a trial uses it: the core (``totter.experiments``)
never imports a kind's module, and an optional dependency missing is found out by the
kind that needs it. Adding a kind is one module and one :func:`register` line; no code
outside the two names it (the command line's help text describes the browser's options).

A factory takes the trial's settings (any object with ``representation``, ``fitness``,
``max_updates`` and ``evaluator_settings``, the kind's own settings, such as a
:class:`~totter.experiments.config.TrialConfig`) and the native threads per batch.

A kind's settings class is a frozen dataclass whose fields (with defaults) are the
settings a trial of that kind may give, at the top level of its TOML and stored JSON. It
checks its own values when made (raising
:class:`~totter.experiments.tomllines.ConfigError` naming the setting) and may have:

- ``check(trial)``: the rules between its settings and the rest of the trial;
- ``describe(trial)``: what ``totter evolve`` says before the trial plays;
- ``STORED_ONLY_WHEN_SET``: settings left out of the stored form at their default;
- ``MAX_PAGES``: the most pages it plays at once (``totter evolve --pages``).
"""

from __future__ import annotations

import dataclasses
import importlib
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from totter.errors import InputError


@dataclass(frozen=True)
class EvaluatorKind:
    """One registered evaluator kind.

    Attributes:
        name: What a trial's ``evaluator`` setting says.
        entry_point: ``"module:function"``: ``function(settings, threads)`` makes one.
        requirement: ``"module:function"``: ``function()`` says why this machine cannot
            run the kind (a missing program), or None; omitted when nothing is needed.
        extra: The package extra that installs the kind's Python dependencies.
        in_process: Whether its trials must run one at a time in the main process
            (a browser), never in a worker pool or on Dask.
        settings: ``"module:Class"``: the dataclass of its own settings (see the module
            docstring); omitted for a kind that has none.
        where: Where it plays, for messages (``"in a browser"``).
    """

    name: str
    entry_point: str
    requirement: str | None = None
    extra: str | None = None
    in_process: bool = False
    settings: str | None = None
    where: str = "on the engine"

    def settings_class(self) -> type | None:
        """The kind's settings dataclass (None when it has none), loaded now."""
        return None if self.settings is None else _resolve(self.settings)

    def setting_names(self) -> tuple[str, ...]:
        """The names of the kind's own settings, in their declared order."""
        cls = self.settings_class()
        return () if cls is None else tuple(f.name for f in dataclasses.fields(cls))


#: The registered kinds, by name, in registration order.
EVALUATORS: dict[str, EvaluatorKind] = {}


def register(kind: EvaluatorKind) -> EvaluatorKind:
    """Add an evaluator kind (a name given twice is an error)."""
    if kind.name in EVALUATORS:
        raise InputError(f"an evaluator kind {kind.name!r} is already registered")
    EVALUATORS[kind.name] = kind
    return kind


def _resolve(entry_point: str) -> Callable[..., Any]:
    module, _, attr = entry_point.partition(":")
    return getattr(importlib.import_module(module), attr)


def evaluator_kind(name: str) -> EvaluatorKind:
    """The kind registered as ``name``.

    Raises:
        ValueError: For a name no kind has.
    """
    try:
        return EVALUATORS[name]
    except KeyError:
        known = ", ".join(EVALUATORS)
        raise InputError(f"unknown evaluator {name!r} (valid: {known})") from None


def setting_owner(key: str) -> EvaluatorKind | None:
    """The registered kind whose own settings have ``key`` (each kind's class is loaded)."""
    return next((k for k in EVALUATORS.values() if key in k.setting_names()), None)


def missing_requirement(name: str) -> str | None:
    """Why this machine cannot run evaluator kind ``name``, or None when it can."""
    kind = evaluator_kind(name)
    if kind.requirement is None:
        return None
    try:
        check = _resolve(kind.requirement)
    except ImportError as exc:  # the kind's extra is not installed
        hint = f" (pip install totter[{kind.extra}])" if kind.extra else ""
        return f"{exc.name} is not installed{hint}"
    return check()


def make_evaluator(name: str, settings: Any, threads: int | None = 1) -> Any:
    """A new evaluator of kind ``name`` for ``settings``.

    Args:
        name: The kind.
        settings: The trial's settings (see the module docstring).
        threads: Native engine threads per batch (kinds that play elsewhere ignore it).
    """
    return _resolve(evaluator_kind(name).entry_point)(settings, threads)


def engine_evaluator(settings: Any, threads: int | None = 1) -> Any:
    """The engine's evaluator (or a controller's) for ``settings``."""
    from totter.evaluation.controller import evaluator_for

    return evaluator_for(
        settings.representation,
        fitness=settings.fitness,
        max_updates=settings.max_updates,
        threads=threads,
    )


register(EvaluatorKind("engine", "totter.evaluation.registry:engine_evaluator"))
register(
    EvaluatorKind(
        "browser",
        "totter.browser.evaluator:from_settings",
        requirement="totter.browser.interface:missing_requirement",
        extra="web",
        in_process=True,
        settings="totter.browser.kind:BrowserSettings",
        where="in a browser",
    )
)
