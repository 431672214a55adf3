"""A run's history: one record per budget evaluation, for MBF / MAF curves."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from totter.errors import InputError
from totter.ga.initialisation import SeedingStats


def _num(x: float) -> float | None:
    return None if isinstance(x, float) and math.isnan(x) else x


def _unnum(x: float | None) -> float:
    return math.nan if x is None else float(x)


@dataclass
class History:
    """Everything recorded during a run, one entry per budget evaluation.

    Entry ``i`` describes the run after its ``i``-th budget evaluation (0-based). The
    initial population's evaluations are the first N entries.

    Attributes:
        evaluations: Budget evaluations used so far (``i + 1``, plus the seeding
            evaluations when they count toward the budget).
        fitness: The fitness of evaluation ``i`` itself.
        distance: Its distance in metres (NaN when the evaluator reports none).
        best_fitness: Best fitness of any individual evaluated so far (the run's
            best-so-far; averaged over trials this is the MBF curve).
        best_genome: The genome with that fitness (the earliest on ties).
        mean_fitness: Mean fitness of the population after the step that used
            evaluation ``i`` (for the initial population: its mean once evaluated;
            averaged over trials, the MAF curve).
        initial_best_fitness: Best fitness in the evaluated initial population.
        initial_mean_fitness: Mean fitness of the initial population.
        initial_best_distance: Largest distance in the initial population (NaN if none).
        seeding: Seeding statistics, or ``None`` for random initialisation.
        final_population: The population at the end.
        final_fitness: Its fitness values.
    """

    evaluations: list[int] = field(default_factory=list)
    fitness: list[float] = field(default_factory=list)
    distance: list[float] = field(default_factory=list)
    best_fitness: list[float] = field(default_factory=list)
    best_genome: list[Any] = field(default_factory=list)
    mean_fitness: list[float] = field(default_factory=list)
    initial_best_fitness: float = math.nan
    initial_mean_fitness: float = math.nan
    initial_best_distance: float = math.nan
    seeding: SeedingStats | None = None
    final_population: list[Any] = field(default_factory=list)
    final_fitness: list[float] = field(default_factory=list)

    def __len__(self) -> int:
        return len(self.evaluations)

    @property
    def best(self) -> tuple[Any, float]:
        """The best genome found and its fitness."""
        if not self.best_fitness:
            raise InputError("the history is empty")
        return self.best_genome[-1], self.best_fitness[-1]

    @property
    def best_distance(self) -> float:
        """The largest distance reached by any budget evaluation (NaN if none)."""
        vals = [d for d in self.distance if not math.isnan(d)]
        return max(vals) if vals else math.nan

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict (NaN becomes ``None``; genomes as lists)."""
        return {
            "evaluations": list(self.evaluations),
            "fitness": [_num(x) for x in self.fitness],
            "distance": [_num(x) for x in self.distance],
            "best_fitness": [_num(x) for x in self.best_fitness],
            "best_genome": [_jsonable(g) for g in self.best_genome],
            "mean_fitness": [_num(x) for x in self.mean_fitness],
            "initial_best_fitness": _num(self.initial_best_fitness),
            "initial_mean_fitness": _num(self.initial_mean_fitness),
            "initial_best_distance": _num(self.initial_best_distance),
            "seeding": None if self.seeding is None else self.seeding.to_dict(),
            "final_population": [_jsonable(g) for g in self.final_population],
            "final_fitness": [_num(x) for x in self.final_fitness],
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> History:
        """Inverse of :meth:`to_dict` (genes of pairs come back as tuples)."""
        return cls(
            evaluations=[int(x) for x in data["evaluations"]],
            fitness=[_unnum(x) for x in data["fitness"]],
            distance=[_unnum(x) for x in data["distance"]],
            best_fitness=[_unnum(x) for x in data["best_fitness"]],
            best_genome=[_genome(g) for g in data["best_genome"]],
            mean_fitness=[_unnum(x) for x in data["mean_fitness"]],
            initial_best_fitness=_unnum(data["initial_best_fitness"]),
            initial_mean_fitness=_unnum(data["initial_mean_fitness"]),
            initial_best_distance=_unnum(data["initial_best_distance"]),
            seeding=None if data.get("seeding") is None else SeedingStats(**data["seeding"]),
            final_population=[_genome(g) for g in data.get("final_population", [])],
            final_fitness=[_unnum(x) for x in data.get("final_fitness", [])],
        )


def _jsonable(genome: list[Any]) -> list[Any]:
    return [list(g) if isinstance(g, tuple) else g for g in genome]


def _genome(obj: list[Any]) -> list[Any]:
    return [tuple(g) if isinstance(g, list) else g for g in obj]
