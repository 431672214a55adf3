"""One trial: run a trial's GA through recording evaluators, and what it produced.

Every trial is independent and fully determined by its :class:`TrialConfig` (which holds
its seed), so a study gives the same store whatever the executor (local processes or
Dask), the number of workers or the order in which trials run.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field, fields
from typing import Any

from totter.experiments.config import TrialConfig
from totter.experiments.recording import EvaluationCounter, RecordingEvaluator, genome_json
from totter.experiments.store import EvaluationRow, Store

#: The fields of a :class:`TrialResult` its stored summary leaves out: the curves (stored
#: apart) and the counts that depend on what ran before.
_UNSUMMARISED = frozenset({"best_curve", "mean_curve", "engine_runs", "memo_hits"})


@dataclass
class TrialResult:
    """What a finished trial produced (also stored as the trial's summary).

    Attributes:
        best_fitness: Best fitness at the end of the budget.
        mean_fitness: Population mean fitness at the end of the budget.
        initial_best_fitness: Best fitness of the initial population.
        best_genome: The best genome's JSON text.
        best_status: Outcome of the best genome's evaluation.
        best_distance: Its distance (m).
        best_game_seconds: Its game seconds.
        evaluations: Budget evaluations used.
        seed_evaluations: Seeding evaluations used.
        best_curve: Best fitness after each budget evaluation.
        mean_curve: Population mean fitness after each budget evaluation.
        extra: Other GA statistics (seeding stats, ...).
        engine_runs: Genomes this run of the trial sent to the engine (both phases).
        memo_hits: Genomes answered from the store's memo instead (both phases).

    ``engine_runs`` and ``memo_hits`` depend on what other trials stored before and on
    resumes, so they are not part of the stored summary.
    """

    best_fitness: float
    mean_fitness: float
    initial_best_fitness: float
    best_genome: str
    best_status: str
    best_distance: float
    best_game_seconds: float
    evaluations: int
    seed_evaluations: int
    best_curve: list[float] = field(repr=False, default_factory=list)
    mean_curve: list[float] = field(repr=False, default_factory=list)
    extra: dict[str, Any] = field(default_factory=dict)
    engine_runs: int = 0
    memo_hits: int = 0

    def summary(self) -> dict[str, Any]:
        """The JSON-ready summary: every field, in their order, but the curves and counts."""
        return {f.name: getattr(self, f.name) for f in fields(self) if f.name not in _UNSUMMARISED}


def run_trial(
    cfg: TrialConfig,
    *,
    store: Store | None = None,
    trial_id: int | None = None,
    stop: Callable[[], bool] | None = None,
    counter: EvaluationCounter | None = None,
    threads: int | None = 1,
    log: list | None = None,
    evaluator_hook: Callable[[Any, str], Any] | None = None,
) -> TrialResult:
    """Run one trial (in this process), storing evaluations if a store is given.

    Args:
        cfg: The trial's configuration, seed included.
        store: Store to write to; evaluations already stored for ``trial_id`` are replayed.
        trial_id: The trial's row id in ``store``.
        stop: Polled before each batch; True stops the trial with TrialInterruptedError.
        counter: Progress counter.
        threads: Native threads per rollout (1 when trials run in parallel processes).
        log: Optional list receiving (phase, index, genome JSON, Evaluation) per evaluation.
        evaluator_hook: ``hook(evaluator, phase)`` may replace the engine evaluator of a
            phase before it is wrapped (the Dask runner spreads large seeding pools).

    Returns:
        The trial's result.
    """
    from totter.experiments import gaadapter

    counter = counter if counter is not None else EvaluationCounter()
    stored_budget: list[EvaluationRow] = []
    stored_seed: list[EvaluationRow] = []
    if store is not None and trial_id is not None:
        stored_budget = store.evaluations(trial_id, "budget")
        stored_seed = store.evaluations(trial_id, "seed")

    def wrap(inner: Any, phase: str) -> RecordingEvaluator:
        if evaluator_hook is not None:
            inner = evaluator_hook(inner, phase)
        return RecordingEvaluator(
            inner,
            phase,
            trial_id=trial_id,
            store=store,
            stored=stored_seed if phase == "seed" else stored_budget,
            stop=stop,
            counter=counter,
            log=log,
        )

    out = gaadapter.run_ga(cfg, wrap, threads=threads)
    budget_eval, seed_eval = out.budget_evaluator, out.seed_evaluator
    evaluators = [e for e in (budget_eval, seed_eval) if e is not None]
    history = out.history
    rep = budget_eval.representation
    best_curve = [float(x) for x in history.best_fitness]
    mean_curve = [float(x) for x in history.mean_fitness]
    best_genome = history.best_genome[-1] if len(history.best_genome) else None
    best_text = genome_json(rep, best_genome) if best_genome is not None else ""
    best_ev = budget_eval.cache.get(best_text)
    if best_ev is None and seed_eval is not None:
        best_ev = seed_eval.cache.get(best_text)
    best_row = (
        (best_ev.status, float(best_ev.distance), float(best_ev.game_seconds)) if best_ev else None
    )
    return TrialResult(
        best_fitness=best_curve[-1] if best_curve else math.nan,
        mean_fitness=mean_curve[-1] if mean_curve else math.nan,
        initial_best_fitness=float(history.initial_best_fitness),
        best_genome=best_text,
        best_status=best_row[0] if best_row else "unknown",
        best_distance=best_row[1] if best_row else math.nan,
        best_game_seconds=best_row[2] if best_row else math.nan,
        evaluations=budget_eval.next_index,
        seed_evaluations=seed_eval.next_index if seed_eval is not None else 0,
        best_curve=best_curve,
        mean_curve=mean_curve,
        extra={
            **out.extra,
            # Distinct genomes (the engine runs needed without the store's memo); the same
            # however often resumed.
            "distinct_genomes": len(budget_eval.cache),
            "distinct_seed_genomes": len(seed_eval.cache) if seed_eval is not None else 0,
        },
        engine_runs=sum(e.engine_runs for e in evaluators),
        memo_hits=sum(e.memo_hits for e in evaluators),
    )


def run_stored_trial(store: Store, trial_id: int, cfg: TrialConfig, **kwargs: Any) -> TrialResult:
    """Run (or finish) a stored trial and store its history and summary.

    A trial already done is replayed from the store and left as it is.

    Args:
        store: The run's open store.
        trial_id: The trial's row id.
        cfg: Its configuration.
        **kwargs: Passed to :func:`run_trial` (``stop``, ``counter``, ``threads``...).

    Raises:
        TrialInterruptedError: When ``stop`` returns True (everything so far is stored).
    """
    done = store.trial(trial_id).status == "done"
    start = time.perf_counter()
    result = run_trial(cfg, store=store, trial_id=trial_id, **kwargs)
    if not done:
        store.finish_trial(
            trial_id,
            result.best_curve,
            result.mean_curve,
            result.summary(),
            time.perf_counter() - start,
        )
    return result
