"""The default evaluator: decode a batch and run it with one native ``rollout`` call."""

from __future__ import annotations

import logging
import math
from collections.abc import Callable, Hashable, Sequence
from typing import Any

import numpy as np

from totter.errors import InputError
from totter.evaluation.base import Evaluation, Variants, check_settings
from totter.fitness import get_fitness
from totter.gaits.base import Genome, Representation
from totter.gaits.registry import REPRESENTATIONS, get_representation
from totter.game import DEFAULT_MAX_UPDATES, EFFECTIVE_MASKS, GAME_VERSION, PrefixCache, rollout

log = logging.getLogger(__name__)

#: Most rows memo_text keeps for evaluate before it starts afresh (evaluate empties it).
_MAX_DECODED = 1024

_SHARED_PREFIX_CACHE: PrefixCache | None = None


def shared_prefix_cache() -> PrefixCache:
    """The process's prefix cache, shared by its engine evaluators (made on first use).

    Snapshots depend only on the keys played, not on the representation, fitness or time
    limit, so one cache serves a trial's seeding and budget evaluators, and the trials a
    worker process runs one after another.
    """
    global _SHARED_PREFIX_CACHE
    if _SHARED_PREFIX_CACHE is None:
        _SHARED_PREFIX_CACHE = PrefixCache()
    return _SHARED_PREFIX_CACHE


def reset_shared_prefix_cache() -> None:
    """Drop the process's prefix cache (its memory, and what it knows).

    Evaluators made afterwards share a new, empty cache; existing ones keep theirs.
    Results never depend on it; timings do (a test that kills a run part-way wants the
    run to take its full time).
    """
    global _SHARED_PREFIX_CACHE
    _SHARED_PREFIX_CACHE = None


class EngineEvaluator(Variants):
    """Evaluate genomes on the native engine, a whole batch per ``rollout`` call.

    Args:
        representation: A representation name (see ``REPRESENTATIONS``) or instance.
        fitness: A fitness name (see ``FITNESS``).
        max_updates: Time limit per run in updates (1350 = 45 game seconds).
        threads: Native threads for ``rollout`` (``None``: all cores). Results do not
            depend on it.
        prefix_cache: Start runs from snapshots of earlier runs that begin the same way
            (see :class:`totter.game.PrefixCache`): ``True`` (default) shares one cache
            with every evaluator of this process, ``False`` uses none, or pass a cache.
            Results do not depend on it.

    A genome that fails to decode, or a run whose distance or timer comes back NaN,
    becomes an ``"error"`` evaluation with ``WORST_FITNESS`` and is logged.

    Example:
        >>> ev = EngineEvaluator("bitmask", max_updates=300)
        >>> [e.status for e in ev.evaluate([["P"] * 20])]
        ['timeout']
    """

    def __init__(
        self,
        representation: str | Representation,
        fitness: str = "paper",
        max_updates: int = DEFAULT_MAX_UPDATES,
        threads: int | None = None,
        prefix_cache: bool | PrefixCache = True,
    ) -> None:
        self.representation = get_representation(representation)
        self.max_updates = check_settings(fitness, max_updates)
        self.fitness = fitness
        self._fitness_fn = get_fitness(fitness)
        if threads is not None and (
            isinstance(threads, bool) or not isinstance(threads, int) or threads < 1
        ):
            raise InputError(f"threads must be a positive integer or None, got {threads!r}")
        self.threads = threads
        if prefix_cache is True:
            prefix_cache = shared_prefix_cache()
        elif prefix_cache is False:
            prefix_cache = None
        elif not isinstance(prefix_cache, PrefixCache):
            raise TypeError(
                f"prefix_cache must be True, False or a PrefixCache, got {prefix_cache!r}"
            )
        self.prefix_cache: PrefixCache | None = prefix_cache
        #: Genomes evaluated so far by this evaluator.
        self.count = 0
        # Rows decoded by memo_text, for evaluate to reuse: id(genome) -> (a copy of
        # the genome, its rollout row). The experiment runner asks memo_text and then
        # evaluates the same genomes, and decoding is the larger part of both.
        self._decoded: dict[int, tuple[list, np.ndarray]] = {}

    def _kept_settings(self) -> dict[str, Any]:
        return {
            "threads": self.threads,
            "prefix_cache": self.prefix_cache if self.prefix_cache is not None else False,
        }

    def memo_key(self) -> str | None:
        """What, besides the genome, decides this evaluator's results; ``None``: unknown.

        Two evaluators with the same key give the same :class:`Evaluation` for the same
        genome (the engine is deterministic), so results may be shared between them (the
        experiment store's memo). ``None`` means results must not be shared.
        """
        # A subclass evaluates in its own way, a customised representation decodes
        # otherwise than its name says, and a controller's name does not give all of its
        # settings: none of them is covered.
        rep = self.representation
        cls = REPRESENTATIONS.get(rep.name)
        if type(self) is not EngineEvaluator or cls is None or type(rep) is not cls:
            return None
        if getattr(rep, "real_valued", False) or repr(rep) != repr(cls()):
            return None
        return f"engine|{GAME_VERSION}|{rep.name}|{self.fitness}|{self.max_updates}"

    def memo_text(self, genome: Genome) -> str | None:
        """What the genome plays, as text: the effect of its keys over the time limit.

        The game reads only what the keys do (Q+W acts as Q, O+P as O), so two genomes
        whose texts are equal here get the same evaluation from this evaluator; the
        experiment store's memo keys results by it. ``None`` for a genome that does not
        decode.
        """
        try:
            schedule = self.representation.decode(genome)
        except (ValueError, TypeError, KeyError, IndexError):
            return None
        row = schedule.for_rollout(self.max_updates)
        if type(genome) is list:
            if len(self._decoded) >= _MAX_DECODED:
                self._decoded.clear()
            self._decoded[id(genome)] = (list(genome), row)
        played = row if row.size == self.max_updates else np.resize(row, self.max_updates)
        return "played:" + EFFECTIVE_MASKS[played].tobytes().hex()

    def _rollout_row(self, genome: Genome) -> np.ndarray:
        """The genome's rollout row: the one memo_text decoded if it is unchanged."""
        known = self._decoded.get(id(genome)) if type(genome) is list else None
        if known is not None and known[0] == genome:
            return known[1]
        return self.representation.decode(genome).for_rollout(self.max_updates)

    def batch_key(self) -> Hashable | None:
        """Evaluators with equal keys can share one ``rollout`` (see :meth:`evaluate_batches`).

        Rows are decoded by each evaluator's own representation and scored by its own
        fitness, so only the time limit, the threads and the prefix cache must agree. A
        subclass that evaluates in its own way gives ``None``.
        """
        if type(self).evaluate is not EngineEvaluator.evaluate:
            return None
        cache = id(self.prefix_cache) if self.prefix_cache is not None else None
        return ("engine-rollout", self.max_updates, self.threads, cache)

    def evaluate(self, genomes: Sequence[Genome]) -> list[Evaluation]:
        """Evaluate every genome; the result list is in the same order."""
        return self.evaluate_batches([(self, genomes)])[0]

    @classmethod
    def evaluate_batches(
        cls,
        requests: Sequence[tuple[EngineEvaluator, Sequence[Genome]]],
        threads: int | None = None,
    ) -> list[list[Evaluation]]:
        """Evaluate the batches of evaluators with one :meth:`batch_key` in one ``rollout``.

        Each result list is what that evaluator's :meth:`evaluate` gives: a run's bits do
        not depend on the other runs of its batch, nor on ``threads`` (the native threads
        of this call; None: the evaluators' own).
        """
        if len({ev.batch_key() for ev, _ in requests}) > 1:
            raise InputError("evaluate_batches needs evaluators with one batch_key")
        plans = [ev._decode_batch(genomes) for ev, genomes in requests]
        rows = [row for _, batch_rows, _ in plans for row in batch_rows]
        out = None
        if rows:
            first = requests[0][0]
            out = rollout(
                rows,
                first.max_updates,
                loop=True,
                threads=first.threads if threads is None else threads,
                cache=first.prefix_cache,
            )

        def outcome(k: int) -> tuple[str, float, float, int]:
            assert out is not None
            return (
                str(out.status[k]),
                float(out.distance[k]),
                float(out.game_seconds[k]),
                int(out.updates[k]),
            )

        return cls._answers(requests, plans, outcome)

    @staticmethod
    def _answers(
        requests: Sequence[tuple[EngineEvaluator, Sequence[Genome]]],
        plans: Sequence[tuple[list[Evaluation | None], Sequence[Any], list[int]]],
        outcome: Callable[[int], tuple[str, float, float, int]],
    ) -> list[list[Evaluation]]:
        """Each request's results: its planned runs scored from the one batch, in order.

        Args:
            requests: The (evaluator, genomes) pairs of the batch.
            plans: Per request, (its results with the failures filled in, the runs it
                put in the batch, their positions among its genomes).
            outcome: The batch's k-th run as (status, distance, game seconds, updates).
        """
        offset = 0
        answers: list[list[Evaluation]] = []
        for (ev, genomes), (results, batch_runs, where) in zip(requests, plans, strict=True):
            for j, i in enumerate(where):
                results[i] = ev._score(*outcome(offset + j))
            offset += len(batch_runs)
            ev.count += len(genomes)
            answers.append(results)  # type: ignore[arg-type]
        return answers

    def _decode_batch(
        self, genomes: Sequence[Genome]
    ) -> tuple[list[Evaluation | None], list[np.ndarray], list[int]]:
        """(results with the failures filled in, the rollout rows, their batch positions)."""
        results: list[Evaluation | None] = [None] * len(genomes)
        rows: list[np.ndarray] = []
        where: list[int] = []
        for i, genome in enumerate(genomes):
            try:
                rows.append(self._rollout_row(genome))
            except (ValueError, TypeError, KeyError, IndexError) as exc:
                log.warning("genome %d does not decode: %s", i, exc)
                results[i] = Evaluation.failure(f"decode: {exc}")
                continue
            where.append(i)
        self._decoded.clear()
        return results, rows, where

    def _score(self, status: str, distance: float, seconds: float, updates: int) -> Evaluation:
        if not (math.isfinite(distance) and math.isfinite(seconds)):
            log.warning("engine returned distance=%r, game_seconds=%r", distance, seconds)
            return Evaluation.failure(f"engine returned distance={distance}, seconds={seconds}")
        try:
            fit = float(self._fitness_fn(distance, seconds, finished=status == "finished"))
        except ValueError as exc:
            log.warning("fitness failed: %s", exc)
            return Evaluation.failure(f"fitness: {exc}")
        if not math.isfinite(fit):
            return Evaluation.failure(f"fitness is {fit}")
        return Evaluation(fit, distance, seconds, status, updates)

    def __repr__(self) -> str:
        return (
            f"EngineEvaluator({self.representation.name!r}, fitness={self.fitness!r}, "
            f"max_updates={self.max_updates}, threads={self.threads})"
        )
