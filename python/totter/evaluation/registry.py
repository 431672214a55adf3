"""The evaluator kinds a trial can name, each registered by entry point.

As Gymnasium registers its environments, an evaluator kind is a name and the
``"module:function"`` that makes one, resolved only when a trial uses it: the core
(``totter.experiments``, ``totter.search``) names ``"browser"`` without importing the
``browser`` side entry, and an optional dependency missing is found out by the kind that
needs it. Adding a kind is one module with a factory and one :func:`register` line.

A factory takes the trial's settings (any object with ``representation``, ``fitness``,
``max_updates`` and the kind's own fields, such as a
:class:`~totter.experiments.config.TrialConfig`) and the native threads per batch.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any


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
    """

    name: str
    entry_point: str
    requirement: str | None = None
    extra: str | None = None
    in_process: bool = False


#: The registered kinds, by name, in registration order.
EVALUATORS: dict[str, EvaluatorKind] = {}


def register(kind: EvaluatorKind) -> EvaluatorKind:
    """Add an evaluator kind (a name given twice is an error)."""
    if kind.name in EVALUATORS:
        raise ValueError(f"an evaluator kind {kind.name!r} is already registered")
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
        raise ValueError(f"unknown evaluator {name!r} (valid: {known})") from None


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
    )
)
