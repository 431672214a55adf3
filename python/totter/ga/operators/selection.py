"""Parent selection: tournament (the paper's), fitness-proportional and uniform.

Every selection takes the population's fitness array (higher is better) and a
``numpy.random.Generator`` and returns the index of one selected individual.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from totter.errors import InputError


def paper_tournament_size(population: int) -> int:
    """The paper's tournament size, population / 4, rounded down (at least 2, at most N)."""
    return min(population, max(2, population // 4))


class Selection:
    """Base class: ``select(fitness, rng) -> index``."""

    name: ClassVar[str] = ""

    def select(self, fitness: np.ndarray, rng: np.random.Generator) -> int:
        """The index of one selected individual."""
        raise NotImplementedError


class TournamentSelection(Selection):
    """Draw ``size`` distinct individuals uniformly; the fittest wins (ties: first drawn).

    Args:
        size: Tournament size; ``None`` means the paper's population / 4 (see
            :func:`paper_tournament_size`). The original code used 5. Capped at the
            population size.
    """

    name: ClassVar[str] = "tournament"

    def __init__(self, size: int | None = None) -> None:
        if size is not None and (isinstance(size, bool) or not isinstance(size, int) or size < 1):
            raise InputError(f"tournament size must be a positive integer or None, got {size!r}")
        self.size = size

    def size_for(self, population: int) -> int:
        """The tournament size used for a population of ``population``."""
        if self.size is None:
            return paper_tournament_size(population)
        return min(self.size, population)

    def select(self, fitness: np.ndarray, rng: np.random.Generator) -> int:
        """Run one tournament."""
        n = len(fitness)
        idx = rng.choice(n, size=self.size_for(n), replace=False)
        return int(idx[int(np.argmax(np.asarray(fitness)[idx]))])


class RouletteSelection(Selection):
    """Fitness-proportional selection on fitness shifted so the worst is 0.

    When every individual has the same fitness the choice is uniform.
    """

    name: ClassVar[str] = "roulette"

    def select(self, fitness: np.ndarray, rng: np.random.Generator) -> int:
        """Spin the wheel once."""
        f = np.asarray(fitness, dtype=np.float64)
        w = f - f.min()
        total = w.sum()
        if not total > 0:
            return int(rng.integers(len(f)))
        return int(rng.choice(len(f), p=w / total))


class RandomSelection(Selection):
    """Uniform selection (no selection pressure), for baselines and tests."""

    name: ClassVar[str] = "random"

    def select(self, fitness: np.ndarray, rng: np.random.Generator) -> int:
        """Pick uniformly."""
        return int(rng.integers(len(fitness)))


#: Registry of selection operators, keyed by their config name.
SELECTIONS: dict[str, type[Selection]] = {
    cls.name: cls for cls in (TournamentSelection, RouletteSelection, RandomSelection)
}
