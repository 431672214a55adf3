"""The steady-state GA: two parents, two children, each child replacing one individual.

Each step selects two parents (tournament by default), crosses them with probability
0.9 (else copies them), mutates each child with probability 0.15 (or m(t)), and inserts
the children one after the other, each replacing the individual the replacement rule
picks (one of the 5 worst, uniformly and unconditionally, by default; or the paper's
dynamic P_r). The second child's victim is chosen after the first child is in.

Batching (``children_per_step`` > 2): a step then breeds that many children from the
same population before any is inserted, so parents are drawn from a population up to
``children_per_step - 2`` insertions stale. This trades a little selection
responsiveness (fresh children cannot parent within their batch) for larger evaluation
batches; with the default 2 the dynamics are the paper's exactly.
"""

from __future__ import annotations

from typing import ClassVar

from totter.ga.base import GeneticAlgorithm
from totter.ga.operators.replacement import DynamicReplacement, Replacement, WorstK
from totter.ga.schedules import LinearSchedule
from totter.gaits.base import Genome


class SteadyStateGA(GeneticAlgorithm):
    """The paper's steady-state GA (see the module docstring)."""

    name: ClassVar[str] = "steady-state"

    def _setup(self) -> None:
        cfg = self.config
        self.replacement: Replacement = (
            DynamicReplacement(LinearSchedule(*cfg.dynamic_alpha_range))
            if cfg.replacement_rule == "dynamic"
            else WorstK(cfg.replacement_k)
        )

    def _ask_step(self, limit: int) -> list[Genome]:
        return self._breed(min(self.config.children_per_step, limit), self._step_t)

    def _tell_step(self, genomes: list[Genome], fitness: list[float]) -> None:
        horizon = self._horizon()
        for g, f in zip(genomes, fitness, strict=True):
            i = self.replacement.choose(self.fitness, self.rng, self._step_t, horizon)
            self.population[i] = g
            self.fitness[i] = f
