"""The result of one evaluation, and the protocol every evaluator implements."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from typing import Any, ClassVar, Protocol, Self, runtime_checkable

import numpy as np

from totter.errors import InputError, TotterError
from totter.fitness import FITNESS, WORST_FITNESS
from totter.gaits.base import Genome, Representation
from totter.game import MAX_UPDATES_LIMIT, RUN_STATUS

#: Status values an :class:`Evaluation` may carry.
STATUSES: tuple[str, ...] = (*(str(s) for s in RUN_STATUS), "error")


@dataclass(frozen=True)
class Evaluation:
    """The outcome of one genome's run and its fitness.

    Attributes:
        fitness: The fitness (higher is better); ``WORST_FITNESS`` on error.
        distance: Distance at the end of the run, in metres (NaN on error).
        game_seconds: The game's timer at the end of the run (NaN on error).
        status: ``"fallen"``, ``"finished"``, ``"timeout"`` or ``"error"``.
        updates: Updates run (0 on error).
        error: What went wrong, for ``status == "error"``.
    """

    fitness: float
    distance: float
    game_seconds: float
    status: str
    updates: int
    error: str | None = None

    def __post_init__(self) -> None:
        if self.status not in STATUSES:
            raise InputError(f"unknown status {self.status!r} (valid: {', '.join(STATUSES)})")

    @property
    def ok(self) -> bool:
        """Whether the evaluation succeeded."""
        return self.status != "error"

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict (NaN floats become ``None``)."""
        out = asdict(self)
        for key in ("fitness", "distance", "game_seconds"):
            if isinstance(out[key], float) and math.isnan(out[key]):
                out[key] = None
        return out

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Evaluation:
        """Inverse of :meth:`to_dict`."""
        vals = dict(data)
        for key in ("fitness", "distance", "game_seconds"):
            if vals.get(key) is None:
                vals[key] = math.nan
        return cls(**vals)

    @classmethod
    def failure(cls, error: str) -> Evaluation:
        """An error evaluation: worst fitness, NaN outcome, the message kept."""
        return cls(WORST_FITNESS, math.nan, math.nan, "error", 0, error)


class EvaluatorFailedError(TotterError, RuntimeError):
    """An evaluator that cannot go on (its player failed run after run).

    The trial stops, and what is stored stays, to be resumed once the cause is fixed.
    """


@runtime_checkable
class Evaluator(Protocol):
    """Evaluates batches of genomes of one representation.

    Attributes:
        representation: The representation of the genomes it takes.
        max_updates: The evaluation time limit, in game updates.
    """

    representation: Representation
    max_updates: int

    def evaluate(self, genomes: Sequence[Genome]) -> list[Evaluation]:
        """One :class:`Evaluation` per genome, in the same order."""
        ...


@runtime_checkable
class ReportsEach(Evaluator, Protocol):
    """An evaluator that reports each evaluation as it ends (a slow one: a browser).

    It says ``reports_each = True`` and calls ``on_each(position, evaluation)`` as each
    genome's evaluation ends, in any order, each position once; it still returns the
    whole batch. A store then commits every evaluation as it comes, so a kill in the
    middle of a batch loses at most the evaluations in flight. Evaluators that answer a
    batch at once (the engine) need not: their batch is stored in one transaction.
    """

    reports_each: bool

    def evaluate(
        self,
        genomes: Sequence[Genome],
        on_each: Callable[[int, Evaluation], None] | None = None,
    ) -> list[Evaluation]:
        """One :class:`Evaluation` per genome, in the same order; ``on_each`` as each ends."""
        ...


def check_settings(fitness: str, max_updates: object) -> int:
    """Check the settings every evaluator shares; return the time limit as an int.

    Args:
        fitness: A name in ``totter.fitness.FITNESS``.
        max_updates: The time limit in updates, 1..``MAX_UPDATES_LIMIT``.

    Raises:
        ValueError: Naming the bad setting and the valid choices or range.
    """
    if not isinstance(fitness, str) or fitness not in FITNESS:
        raise InputError(f"unknown fitness {fitness!r} (valid: {', '.join(FITNESS)})")
    if isinstance(max_updates, bool) or not isinstance(max_updates, (int, np.integer)):
        raise InputError(f"max_updates must be an integer, got {max_updates!r}")
    if not 1 <= max_updates <= MAX_UPDATES_LIMIT:
        raise InputError(f"max_updates must be in 1..{MAX_UPDATES_LIMIT}, got {max_updates}")
    return int(max_updates)


class Variants:
    """``variant()`` for an evaluator class: the same kind, another fitness or limit.

    A class names in :attr:`kept_settings` the constructor's other keyword arguments,
    which a variant keeps (or overrides :meth:`_kept_settings` where an argument is not
    kept as is in the attribute of its name); the constructor takes the representation
    first, then ``fitness`` and ``max_updates`` by keyword.
    """

    representation: Any
    fitness: str
    max_updates: int
    #: The constructor's keyword arguments, beside fitness and limit, that a variant
    #: keeps, each read from the attribute of the same name.
    kept_settings: ClassVar[tuple[str, ...]] = ()

    def _kept_settings(self) -> dict[str, Any]:
        """The constructor's keyword arguments, beside fitness and limit, that a variant keeps."""
        return {name: getattr(self, name) for name in self.kept_settings}

    def variant(self, *, fitness: str | None = None, max_updates: int | None = None) -> Self:
        """A new evaluator like this one with another fitness and/or time limit."""
        return type(self)(  # type: ignore[call-arg]
            self.representation,
            fitness=self.fitness if fitness is None else fitness,
            max_updates=self.max_updates if max_updates is None else max_updates,
            **self._kept_settings(),
        )
