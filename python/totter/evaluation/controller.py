"""Evaluate feedback-controller genomes in the engine: one batched, threaded native call.

The controller's policy runs inside the engine's update loop (no Python per update); the
result of a genome is the same as replaying its decoded schedule with ``EngineEvaluator``,
which would run the engine twice.
"""

from __future__ import annotations

import logging
from collections.abc import Hashable, Sequence
from typing import Any

from totter.errors import InputError
from totter.evaluation.base import Evaluation
from totter.evaluation.engine import EngineEvaluator
from totter.gaits.base import Genome, Representation
from totter.game import DEFAULT_MAX_UPDATES, RUN_STATUS

log = logging.getLogger(__name__)


class ControllerEvaluator(EngineEvaluator):
    """Evaluate controller genomes natively, a whole batch per engine call.

    Args:
        representation: ``"controller"``, ``"controller-mlp"`` or a
            :class:`~totter.gaits.controller.Controller` instance.
        fitness: A fitness name (see ``FITNESS``).
        max_updates: Time limit per run in updates (1350 = 45 game seconds).
        threads: Native threads (``None``: all cores); results do not depend on it.

    A genome that fails validation becomes an ``"error"`` evaluation with
    ``WORST_FITNESS`` (logged), as with :class:`EngineEvaluator`.

    Example:
        >>> import numpy as np
        >>> from totter.gaits import get_representation
        >>> ev = ControllerEvaluator("controller", max_updates=300)
        >>> g = get_representation("controller").random(np.random.default_rng(0))
        >>> ev.evaluate([g])[0].status in ("fallen", "timeout")
        True
    """

    def __init__(
        self,
        representation: str | Representation = "controller",
        fitness: str = "paper",
        max_updates: int = DEFAULT_MAX_UPDATES,
        threads: int | None = None,
    ) -> None:
        super().__init__(representation, fitness, max_updates, threads)
        if not hasattr(self.representation, "run"):
            raise InputError(
                f"ControllerEvaluator needs a controller representation, not "
                f"{self.representation.name}"
            )

    def _kept_settings(self) -> dict[str, Any]:
        return {"threads": self.threads}

    def batch_key(self) -> Hashable | None:
        """Controller evaluators with equal keys share one native call.

        The controllers must be the same (kind, hidden units, decision interval), as must
        the time limit and the threads; a subclass that evaluates in its own way gives
        ``None``.
        """
        if type(self).evaluate is not ControllerEvaluator.evaluate:
            return None
        rep = self.representation
        return ("controller", type(rep), repr(rep), self.max_updates, self.threads)

    def evaluate(self, genomes: Sequence[Genome]) -> list[Evaluation]:
        """Evaluate every genome; the result list is in the same order."""
        return self.evaluate_batches([(self, genomes)])[0]

    @classmethod
    def evaluate_batches(  # type: ignore[override]
        cls,
        requests: Sequence[tuple[ControllerEvaluator, Sequence[Genome]]],
        threads: int | None = None,
    ) -> list[list[Evaluation]]:
        """Evaluate the batches of evaluators with one :meth:`batch_key` in one native call.

        Each result list is what that evaluator's :meth:`evaluate` gives, whatever
        ``threads`` (the native threads of this call; None: the evaluators' own).
        """
        if len({ev.batch_key() for ev, _ in requests}) > 1:
            raise InputError("evaluate_batches needs evaluators with one batch_key")
        plans = [ev._validate_batch(genomes) for ev, genomes in requests]
        ok = [g for _, batch_ok, _ in plans for g in batch_ok]
        first = requests[0][0]
        if ok:
            status, updates, distance, seconds, _ = first.representation.run(  # type: ignore[attr-defined]
                ok, first.max_updates, threads=first.threads if threads is None else threads
            )

        def outcome(k: int) -> tuple[str, float, float, int]:
            return (
                str(RUN_STATUS[int(status[k])]),
                float(distance[k]),
                float(seconds[k]),
                int(updates[k]),
            )

        return cls._answers(requests, plans, outcome)  # type: ignore[arg-type]

    def _validate_batch(
        self, genomes: Sequence[Genome]
    ) -> tuple[list[Evaluation | None], list[Genome], list[int]]:
        """(results with the invalid genomes filled in, the valid genomes, their positions)."""
        rep = self.representation
        results: list[Evaluation | None] = [None] * len(genomes)
        ok: list[Genome] = []
        where: list[int] = []
        for i, genome in enumerate(genomes):
            try:
                rep.validate(genome)
            except (ValueError, TypeError) as exc:
                log.warning("genome %d is not a valid controller: %s", i, exc)
                results[i] = Evaluation.failure(f"decode: {exc}")
                continue
            ok.append(list(genome))
            where.append(i)
        return results, ok, where

    def __repr__(self) -> str:
        return (
            f"ControllerEvaluator({self.representation.name!r}, fitness={self.fitness!r}, "
            f"max_updates={self.max_updates}, threads={self.threads})"
        )


def evaluator_for(
    representation: str | Representation,
    fitness: str = "paper",
    max_updates: int = DEFAULT_MAX_UPDATES,
    threads: int | None = None,
) -> EngineEvaluator:
    """The in-process evaluator for a representation.

    :class:`ControllerEvaluator` for controller genomes, otherwise :class:`EngineEvaluator`.
    """
    from totter.gaits.registry import get_representation

    rep = get_representation(representation)
    cls = ControllerEvaluator if getattr(rep, "real_valued", False) else EngineEvaluator
    return cls(rep, fitness=fitness, max_updates=max_updates, threads=threads)
