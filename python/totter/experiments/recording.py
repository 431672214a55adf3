"""The recording evaluator: every evaluation stored as it comes, stored ones replayed.

Resume works by replay: a trial that was interrupted is run again from its seed, and
every evaluation whose index is already in the store is answered from the store instead of
the engine (the genome asked for must match the stored one, which checks determinism).
Because the GA's ``ask()`` sequence depends only on its config, seed and the evaluation
results (see docs/interfaces.md), the resumed trial continues exactly where the killed one
stopped and ends with exactly what an uninterrupted run would have stored.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from totter.errors import TotterError
from totter.experiments import records
from totter.experiments.store import EvaluationRow, MemoEntry, Store, memo_key


class TrialInterruptedError(Exception):
    """Raised inside a trial when the user asked to stop (Ctrl-C)."""


class ReplayMismatchError(TotterError, RuntimeError):
    """A resumed trial asked for a genome other than the stored one (non-determinism)."""


def genome_json(representation: Any, genome: Any) -> str:
    """Compact canonical JSON of a genome, as stored.

    A genome the representation rejects (it will be an ``error`` evaluation) is stored
    as its plain JSON form, so a bad genome never stops a trial.
    """
    try:
        obj = representation.to_json(genome)
    except (ValueError, TypeError, KeyError, IndexError):
        obj = [list(g) if isinstance(g, tuple) else g for g in genome]
    return json.dumps(obj, separators=(",", ":"), default=str)


@dataclass
class EvaluationCounter:
    """Evaluations done in this process, and the best budget fitness (for progress).

    Attributes:
        evaluations: Evaluations answered (both phases, replayed ones included).
        best: The best budget fitness seen.
    """

    evaluations: int = 0
    best: float = -math.inf


def memoisable(ev: Any) -> bool:
    """Whether an evaluation may be shared through the store's memo.

    Errors may be passing (a lost worker, ...), so they are never shared; nor is a
    negative zero, which SQLite stores as 0.0 (a memo hit must give the very same floats).
    """
    if ev.status == "error" or ev.error is not None:
        return False
    values = (ev.distance, ev.game_seconds, ev.fitness)
    return not any(x == 0.0 and math.copysign(1.0, x) < 0 for x in values)


def reports_each(evaluator: Any) -> bool:
    """Whether ``evaluator`` reports each evaluation as it ends.

    Such an evaluator says ``reports_each = True`` and takes
    ``evaluate(genomes, on_each=None)``, calling ``on_each(position, evaluation)`` as each
    genome's evaluation ends (see :class:`totter.evaluation.base.ReportsEach`).
    """
    return getattr(evaluator, "reports_each", False) is True


class RecordingEvaluator:
    """Wrap an evaluator: store every evaluation, and answer stored ones on resume.

    Genomes are answered, in this order, from the trial's stored evaluations (resume),
    from this evaluator's own cache (a genome asked for again), from the store's memo
    (shared by every trial and worker of the run, for an ``inner`` whose ``memo_key()``
    says what decides its results) and last from ``inner``.

    Args:
        inner: The evaluator that really runs the engine.
        phase: ``"budget"`` or ``"seed"``: the stored phase of these evaluations.
        trial_id: The trial's row id (with ``store``).
        store: Where to write; ``None`` keeps nothing (``totter evolve`` without a run).
        stored: Evaluations of this phase already in the store, in index order.
        stop: Called before each batch; returns True to stop the trial.
        counter: Progress counter updated after each batch.
        log: If given, every (index, genome, Evaluation) is appended (for in-memory runs).
    """

    def __init__(
        self,
        inner: Any,
        phase: str,
        trial_id: int | None = None,
        store: Store | None = None,
        stored: Sequence[EvaluationRow] = (),
        stop: Callable[[], bool] | None = None,
        counter: EvaluationCounter | None = None,
        log: list | None = None,
    ) -> None:
        self.inner = inner
        self.representation = inner.representation
        self.max_updates = inner.max_updates
        self.phase = phase
        self.trial_id = trial_id
        self.store = store
        self.stored = list(stored)
        self.stop = stop
        self.counter = counter if counter is not None else EvaluationCounter()
        self.log = log
        self.next_index = 0
        self.replayed = 0
        self.engine_runs = 0
        self.memo_hits = 0
        self.cache: dict[str, Any] = {}
        identity = getattr(inner, "memo_key", None)
        #: The inner evaluator's result identity (``None``: the memo is not used).
        self.memo_identity: str | None = (
            identity() if callable(identity) and store is not None else None
        )

    def __getattr__(self, name: str) -> Any:
        return getattr(self.inner, name)

    def _memo_text(self, genome: Any, text: str) -> str:
        """What the memo key hashes besides the evaluator's identity.

        The inner evaluator's ``memo_text(genome)`` (what the genome plays, when it can
        say), else the genome's own text.
        """
        played = getattr(self.inner, "memo_text", None)
        got = played(genome) if callable(played) else None
        return got if got is not None else text

    def _recall(self, fresh: dict[str, int], genomes: Sequence[Any]) -> dict[str, bytes]:
        """Answer what the store's memo knows of ``fresh`` (removed from it, cached).

        Args:
            fresh: Genome text -> batch position, for genomes not answered yet.
            genomes: The batch.

        Returns:
            Genome text -> memo key of the genomes still to evaluate (empty without a memo).
        """
        if self.memo_identity is None or not fresh:
            return {}
        keys = {
            text: memo_key(self.memo_identity, self._memo_text(genomes[k], text))
            for text, k in fresh.items()
        }
        hits = self.store.memo_lookup(list(keys.values()))  # type: ignore[union-attr]
        for text, key in keys.items():
            hit = hits.get(key)
            if hit is not None:
                self.cache[text] = records.to_evaluation(hit)
                del fresh[text]
                self.memo_hits += 1
        return {text: keys[text] for text in fresh}

    def _replay(self, k: int, text: str) -> Any:
        """The stored evaluation of batch position ``k``, or None past the stored ones."""
        i = self.next_index + k
        if i >= len(self.stored):
            return None
        row = self.stored[i]
        if row.genome != text:
            raise ReplayMismatchError(
                f"resume of trial {self.trial_id} diverged at {self.phase} evaluation "
                f"{i}: the GA asked for another genome than the stored one (was the "
                "code changed since the run started?)"
            )
        self.replayed += 1
        return records.to_evaluation(row)

    def _run(self, todo: list[int], genomes: list[Any], texts: list[str]) -> None:
        """Evaluate (cache, memo, then ``inner``) and store the batch positions ``todo``.

        An ``inner`` that reports each evaluation as it ends (:func:`reports_each`, a
        browser playing one run after another) has each one committed to the store at
        once, with every position before it, so a kill mid-batch loses at most the run
        in flight. Any other ``inner`` is stored once a batch, in one transaction.
        """
        # Identical genomes give identical runs (the engine is deterministic), so a
        # genome already evaluated in this phase is answered from memory; it still
        # counts as an evaluation and is stored like any other.
        fresh: dict[str, int] = {}
        for k in todo:
            if texts[k] not in self.cache and texts[k] not in fresh:
                fresh[texts[k]] = k
        keys = self._recall(fresh, genomes)
        memo: list[MemoEntry] = []
        pending = list(todo)  # positions not stored yet, in index order

        def learn(text: str, ev: Any) -> None:
            self.cache[text] = ev
            if text in keys and memoisable(ev):
                memo.append(records.to_memo(ev, keys[text]))

        def commit(upto_known: bool) -> None:
            """Store the pending positions (only the leading known ones if ``upto_known``)."""
            n = len(pending)
            if upto_known:
                n = 0
                while n < len(pending) and texts[pending[n]] in self.cache:
                    n += 1
            rows = [
                records.to_row(self.cache[texts[k]], self.phase, self.next_index + k, texts[k])
                for k in pending[:n]
            ]
            if self.store is not None and rows:
                self.store.add_evaluations(self.trial_id, rows, memo=list(memo))
                memo.clear()
            del pending[:n]

        if fresh:
            order = list(fresh)
            batch = [genomes[k] for k in fresh.values()]
            if self.store is not None and reports_each(self.inner):

                def on_each(i: int, ev: Any) -> None:
                    learn(order[i], ev)
                    commit(upto_known=True)

                results = self.inner.evaluate(batch, on_each=on_each)
            else:
                results = self.inner.evaluate(batch)
            for text, ev in zip(order, results, strict=True):
                if text not in self.cache:  # not reported one by one
                    learn(text, ev)
            self.engine_runs += len(fresh)
        commit(upto_known=False)

    def evaluate(self, genomes: Sequence[Any]) -> list[Any]:
        """Evaluate a batch (same order), from the store where possible."""
        if self.stop is not None and self.stop():
            raise TrialInterruptedError
        genomes = list(genomes)
        texts = [genome_json(self.representation, g) for g in genomes]
        out: list[Any] = [self._replay(k, text) for k, text in enumerate(texts)]
        todo = [k for k, ev in enumerate(out) if ev is None]
        if todo:
            self._run(todo, genomes, texts)
            for k in todo:
                out[k] = self.cache[texts[k]]
        for text, ev in zip(texts, out, strict=True):
            self.cache.setdefault(text, ev)
        if self.log is not None:
            for k, ev in enumerate(out):
                self.log.append((self.phase, self.next_index + k, texts[k], ev))
        self.next_index += len(genomes)
        self.counter.evaluations += len(genomes)
        if self.phase == "budget":
            for ev in out:
                if ev.fitness > self.counter.best:
                    self.counter.best = float(ev.fitness)
        return out
