"""CMA-ES (the ``cma`` package) behind the GA's ask/tell interface, for real-valued genomes.

The initial population (random or seeded, as for every GA) is evaluated first; the search
distribution then starts at its best genome with step size ``sigma0`` (the
representation's ``cma_sigma0``, else 0.5 for genes of unit scale) and the population size
``config.population`` as lambda. Each step asks for one generation of lambda genomes (fewer
when the budget runs out; a partial generation is evaluated and recorded but not told to
CMA-ES). Crossover, mutation and selection options are not used.

All sampling comes from the GA's ``numpy.random.Generator`` (passed to ``cma`` as its
``randn``), so a run is determined by the config, the seed and the evaluation results.
Needs the ``gym`` extra (``pip install 'totter[gym]'`` or ``pip install cma``).
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from totter.cma_strategy import cma_strategy, import_cma
from totter.errors import InputError
from totter.ga.base import GeneticAlgorithm
from totter.gaits.base import Genome

#: Default initial step size for genes of unit scale.
DEFAULT_SIGMA0 = 0.5
#: What the cma package is needed by, in the error when it is missing.
NEEDED_BY = "the cma-es algorithm"


class CMAES(GeneticAlgorithm):
    """CMA-ES over fixed-length real-valued genomes (e.g. the ``controller`` representation).

    Args:
        config: The GA configuration (``algorithm="cma-es"``; ``population`` is lambda).
        rng: The random generator (or an int seed).
        budget: Evaluations allowed.
        representation: A representation instance to use instead of the config's.
    """

    name: ClassVar[str] = "cma-es"

    def _setup(self) -> None:
        if not getattr(self.rep, "real_valued", False):
            raise InputError(
                f"cma-es needs real-valued genomes; {self.rep.name} genomes are letters"
            )
        import_cma(NEEDED_BY)  # refuse at once, not after the initial population
        self._es: Any = None
        self._asked: list[np.ndarray] = []

    def _start(self) -> None:
        x0 = np.asarray(self.population[int(np.argmax(self.fitness))], dtype=np.float64)
        sigma0 = float(getattr(self.rep, "cma_sigma0", DEFAULT_SIGMA0))
        self._es = cma_strategy(
            x0,
            sigma0,
            self.config.population,
            self.rng,
            diagonal=x0.size > 200,
            needed_by=NEEDED_BY,
        )

    def _ask_step(self, limit: int) -> list[Genome]:
        xs = self._es.ask()
        self._asked = [np.asarray(x, dtype=np.float64) for x in xs]
        return [[float(v) for v in x] for x in self._asked[:limit]]

    def _tell_step(self, genomes: list[Genome], fitness: list[float]) -> None:
        if len(genomes) == len(self._asked):
            # cma minimises; fitness is maximised.
            self._es.tell(self._asked, [-float(f) for f in fitness])
        self.population = [list(g) for g in genomes]
        self.fitness = np.asarray(fitness, dtype=np.float64)
