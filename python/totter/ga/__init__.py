"""Genetic algorithms over gait genomes, with an ask/tell core.

``totter.ga`` never imports the game: it sees genomes, operators and fitness values, so
it runs on toy problems as well as through an evaluator on the engine.

Example:
    >>> import numpy as np
    >>> cfg = GAConfig(algorithm="steady-state", representation="bitmask", population=10)
    >>> ga = make_algorithm(cfg, np.random.default_rng(0), budget=30)
    >>> class Toy:  # fitness = number of "A" genes
    ...     def evaluate(self, genomes):
    ...         return [float(g.count("A")) for g in genomes]
    >>> history = ga.run(Toy())
    >>> len(history.best_fitness)
    30
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from totter.ga.base import GeneticAlgorithm, as_generator, fitness_of
from totter.ga.cellular import CellularGA, grid_neighbours
from totter.ga.cmaes import CMAES
from totter.ga.config import (
    ALGORITHM_NAMES,
    CELL_REPLACEMENTS,
    CELL_UPDATES,
    MATE_CHOICES,
    NEIGHBOURHOODS,
    GAConfig,
    GAConfigError,
)
from totter.ga.generational import GenerationalGA
from totter.ga.history import History
from totter.ga.initialisation import (
    INITIALISATIONS,
    SEEDING_MAX_UPDATES,
    Initialisation,
    RandomInitialisation,
    Seeding,
    SeedingStats,
)
from totter.ga.operators import (
    CROSSOVERS,
    MUTATIONS,
    REPLACEMENTS,
    SELECTIONS,
)
from totter.ga.schedules import (
    DYNAMIC_ALPHA,
    DYNAMIC_MUTATION,
    LinearSchedule,
    dynamic_mutation_rate,
    replacement_exponent,
    replacement_probabilities,
)
from totter.ga.steady_state import SteadyStateGA
from totter.gaits.base import Genome

#: Registry of GA algorithms, keyed by their config name.
ALGORITHMS: dict[str, type[GeneticAlgorithm]] = {
    cls.name: cls for cls in (SteadyStateGA, GenerationalGA, CellularGA, CMAES)
}
assert tuple(ALGORITHMS) == ALGORITHM_NAMES


def make_algorithm(
    config: GAConfig,
    rng: np.random.Generator | int,
    budget: int | None = None,
    initial_genomes: Sequence[Genome] | None = None,
) -> GeneticAlgorithm:
    """Build the GA ``config.algorithm`` names.

    Args:
        config: The configuration.
        rng: The generator (or an int seed).
        budget: Evaluations allowed (or give it to ``run``).
        initial_genomes: Genomes that take the last places of the initial population.
    """
    return ALGORITHMS[config.algorithm](config, rng, budget, initial_genomes=initial_genomes)


__all__ = [
    "ALGORITHMS",
    "CELL_REPLACEMENTS",
    "CELL_UPDATES",
    "CMAES",
    "CROSSOVERS",
    "DYNAMIC_ALPHA",
    "DYNAMIC_MUTATION",
    "INITIALISATIONS",
    "MATE_CHOICES",
    "MUTATIONS",
    "NEIGHBOURHOODS",
    "REPLACEMENTS",
    "SEEDING_MAX_UPDATES",
    "SELECTIONS",
    "CellularGA",
    "GAConfig",
    "GAConfigError",
    "GenerationalGA",
    "GeneticAlgorithm",
    "History",
    "Initialisation",
    "LinearSchedule",
    "RandomInitialisation",
    "Seeding",
    "SeedingStats",
    "SteadyStateGA",
    "as_generator",
    "dynamic_mutation_rate",
    "fitness_of",
    "grid_neighbours",
    "make_algorithm",
    "replacement_exponent",
    "replacement_probabilities",
]
