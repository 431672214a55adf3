"""Initial populations: random, and the paper's Seeding(M, N).

- :class:`RandomInitialisation`: N genomes from ``representation.random(rng)`` (the
  paper: k ~ U{20..40} genes).
- :class:`Seeding`: M random genomes (the *pool*) are scored by a seeding evaluator
  (distance within a 20 game-second limit by default) and the best N are kept (ties
  keep the earlier pool member). Whether the M seeding evaluations count toward the
  budget is an option (default: no; they are reported separately in the history).

Either way the N initial individuals are then evaluated by the main evaluator, and
those N evaluations count toward the budget.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any, ClassVar

import numpy as np

from totter.errors import InputError
from totter.gaits.base import Genome, Representation
from totter.units import SEEDING_MAX_UPDATES


class Initialisation:
    """Base class for initialisation strategies."""

    name: ClassVar[str] = ""
    #: Whether a seeding pool must be evaluated first.
    seeded: ClassVar[bool] = False

    def pool(self, rep: Representation, n: int, rng: np.random.Generator) -> list[Genome]:
        """The genomes to draw the initial population from (all of them, if not seeded)."""
        raise NotImplementedError


class RandomInitialisation(Initialisation):
    """N random genomes."""

    name: ClassVar[str] = "random"

    def pool(self, rep: Representation, n: int, rng: np.random.Generator) -> list[Genome]:
        """N random genomes."""
        return [rep.random(rng) for _ in range(n)]


class Seeding(Initialisation):
    """Seeding(M, N): keep the N best of M random genomes, ranked by a seeding evaluator.

    Args:
        pool_size: M, the number of random genomes scored (the paper: 500).
        max_updates: Time limit of a seeding evaluation (600 updates = 20 game s).
        fitness: Fitness name the seeding evaluator ranks by (``"distance"``).
        counted: Whether the M seeding evaluations count toward the budget.
    """

    name: ClassVar[str] = "seeded"
    seeded: ClassVar[bool] = True

    def __init__(
        self,
        pool_size: int = 500,
        max_updates: int = SEEDING_MAX_UPDATES,
        fitness: str = "distance",
        counted: bool = False,
    ) -> None:
        for what, v in (("seeding pool size", pool_size), ("seeding max_updates", max_updates)):
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise InputError(f"{what} must be a positive integer, got {v!r}")
        if not isinstance(counted, bool):
            raise InputError(f"seeding 'counted' must be true or false, got {counted!r}")
        self.pool_size = pool_size
        self.max_updates = max_updates
        self.fitness = fitness
        self.counted = counted

    def pool(self, rep: Representation, n: int, rng: np.random.Generator) -> list[Genome]:
        """M random genomes (M must be at least N)."""
        if self.pool_size < n:
            raise InputError(
                f"the seeding pool (M = {self.pool_size}) must be at least the population (N = {n})"
            )
        return [rep.random(rng) for _ in range(self.pool_size)]

    @staticmethod
    def keep(fitness: np.ndarray, n: int) -> np.ndarray:
        """Indices of the ``n`` best pool members, best first (ties: earlier first)."""
        f = np.asarray(fitness, dtype=np.float64)
        order = np.argsort(-f, kind="stable")
        return order[:n]


@dataclass(frozen=True)
class SeedingStats:
    """What seeding did, for the history.

    Attributes:
        pool_size: M.
        kept: N.
        evaluations: Seeding evaluations made (= M).
        counted: Whether they counted toward the budget.
        max_updates: The seeding time limit, in updates.
        pool_best: Best seeding fitness (distance) in the pool.
        pool_mean: Mean seeding fitness of the pool.
        kept_worst: Seeding fitness of the worst kept individual.
        kept_mean: Mean seeding fitness of the kept individuals.
    """

    pool_size: int
    kept: int
    evaluations: int
    counted: bool
    max_updates: int
    pool_best: float
    pool_mean: float
    kept_worst: float
    kept_mean: float

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict."""
        return asdict(self)


#: Registry of initialisation strategies, keyed by their config name.
INITIALISATIONS: dict[str, type[Initialisation]] = {
    cls.name: cls for cls in (RandomInitialisation, Seeding)
}
