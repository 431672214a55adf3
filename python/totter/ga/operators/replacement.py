"""Replacement for the steady-state GA: one of the k worst, or the paper's dynamic rule.

Every rule takes the population's fitness array, a generator, and the time ``t`` and
horizon ``T`` in evaluations (see :mod:`totter.ga.schedules`), and returns the index of
the individual a child replaces (always, unconditionally, as in the paper).
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from totter.errors import InputError
from totter.ga.schedules import LinearSchedule, replacement_probabilities


class Replacement:
    """Base class: ``choose(fitness, rng, t, horizon) -> index``."""

    name: ClassVar[str] = ""

    def choose(
        self, fitness: np.ndarray, rng: np.random.Generator, t: float, horizon: float
    ) -> int:
        """The index to replace."""
        raise NotImplementedError


class WorstK(Replacement):
    """One of the ``k`` worst individuals, uniformly (the paper: k = 5).

    Ties at the boundary are broken by index (stable sort), so it is deterministic.
    """

    name: ClassVar[str] = "worst-k"

    def __init__(self, k: int = 5) -> None:
        if isinstance(k, bool) or not isinstance(k, int) or k < 1:
            raise InputError(f"replacement k must be a positive integer, got {k!r}")
        self.k = k

    def choose(
        self, fitness: np.ndarray, rng: np.random.Generator, t: float, horizon: float
    ) -> int:
        """Pick uniformly among the k worst."""
        order = np.argsort(np.asarray(fitness), kind="stable")
        worst = order[: min(self.k, len(order))]
        return int(worst[int(rng.integers(len(worst)))])


class DynamicReplacement(Replacement):
    """The paper's P_r(x) = (1 - f_x / F)^alpha(t), alpha(t) = 0.5 + 1.5 t / T.

    F is the population's total fitness; the P_r are normalised to a distribution
    (see :func:`~totter.ga.schedules.replacement_probabilities` for edge cases).

    Args:
        alpha: The exponent schedule (default 0.5 -> 2.0 over the budget).
    """

    name: ClassVar[str] = "dynamic"

    def __init__(self, alpha: LinearSchedule | None = None) -> None:
        self.alpha = alpha if alpha is not None else LinearSchedule(0.5, 2.0)

    def choose(
        self, fitness: np.ndarray, rng: np.random.Generator, t: float, horizon: float
    ) -> int:
        """Draw one index from P_r."""
        p = replacement_probabilities(fitness, self.alpha(t, horizon))
        return int(rng.choice(len(p), p=p))


#: Registry of steady-state replacement rules, keyed by their config name.
REPLACEMENTS: dict[str, type[Replacement]] = {cls.name: cls for cls in (WorstK, DynamicReplacement)}
