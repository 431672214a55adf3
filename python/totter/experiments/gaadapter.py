"""The one place where a :class:`TrialConfig` meets ``totter.ga`` and ``totter.evaluation``.

A trial runs as: build the GA from the trial's ``GAConfig`` (``TrialConfig.ga``, made
from its fields and ``options``), seed a ``numpy.random.Generator`` with the trial's seed, and call
``ga.run`` with two evaluators, both wrapped by the caller (to store or replay
evaluations): the main one (the trial's fitness and time limit) and the seeding one
(distance within the seeding limit).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from totter.experiments.config import TrialConfig


@dataclass
class GARun:
    """A finished GA run.

    Attributes:
        history: The GA's ``History``.
        budget_evaluator: The wrapped main evaluator (its ``next_index`` = evaluations).
        seed_evaluator: The wrapped seeding evaluator, or ``None`` for random init.
        extra: JSON-ready statistics (seeding).
    """

    history: Any
    budget_evaluator: Any
    seed_evaluator: Any
    extra: dict[str, Any] = field(default_factory=dict)


def run_ga(cfg: TrialConfig, wrap: Callable[[Any, str], Any], threads: int | None = 1) -> GARun:
    """Run one trial's GA to the end of its budget.

    Args:
        cfg: The trial (its ``seed`` seeds the GA's generator).
        wrap: ``wrap(evaluator, phase)`` returns the evaluator to use for that phase
            (``"budget"`` or ``"seed"``).
        threads: Native engine threads per batch.
    """
    from totter.evaluation.registry import make_evaluator
    from totter.ga import make_algorithm

    rng = np.random.default_rng(cfg.seed)
    start = [cfg.start_genome(i) for i in range(len(cfg.start_genomes))]
    algo = make_algorithm(cfg.ga, rng, budget=cfg.evaluations, initial_genomes=start or None)
    inner = make_evaluator(cfg.evaluator, cfg, threads)
    try:
        budget = wrap(inner, "budget")
        seed = None
        if cfg.init == "seeded":
            seeding = inner.variant(fitness="distance", max_updates=cfg.seeding_max_updates)
            seed = wrap(seeding, "seed")
        history = algo.run(budget, seed_evaluator=seed)
    finally:
        close = getattr(inner, "close", None)
        if callable(close):  # an evaluator's own processes (a browser and its server)
            close()
    extra: dict[str, Any] = {}
    if history.seeding is not None:
        extra["seeding"] = history.seeding.to_dict()
    extra["initial_mean_fitness"] = float(history.initial_mean_fitness)
    return GARun(history=history, budget_evaluator=budget, seed_evaluator=seed, extra=extra)
