"""The generational GA: each generation replaces the whole population.

Each generation breeds N - elitism children (pairs of tournament-selected parents,
crossover, mutation) from the current population; the best ``elitism`` individuals
(0 by default, as in the paper) survive and the children take every other place. If
the budget ends mid-generation, the last, partial generation's children replace the
same number of the worst individuals instead.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from totter.ga.base import GeneticAlgorithm
from totter.gaits.base import Genome


class GenerationalGA(GeneticAlgorithm):
    """The paper's generational GA (see the module docstring)."""

    name: ClassVar[str] = "generational"

    #: Generations completed.
    generation: int = 0

    def _ask_step(self, limit: int) -> list[Genome]:
        n = min(self.config.population - self.config.elitism, limit)
        return self._breed(n, self._step_t)

    def _tell_step(self, genomes: list[Genome], fitness: list[float]) -> None:
        n_children = self.config.population - self.config.elitism
        if len(genomes) == n_children:
            elite = np.argsort(-self.fitness, kind="stable")[: self.config.elitism]
            self.population = [self.population[i] for i in elite] + list(genomes)
            self.fitness = np.concatenate([self.fitness[elite], np.asarray(fitness, float)])
            self.generation += 1
        else:
            worst = np.argsort(self.fitness, kind="stable")[: len(genomes)]
            for i, g, f in zip(worst, genomes, fitness, strict=True):
                self.population[int(i)] = g
                self.fitness[int(i)] = f
