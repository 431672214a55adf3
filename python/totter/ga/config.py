"""The GA configuration: one validated dataclass for every algorithm.

Fields an algorithm does not use are ignored by it (e.g. ``elitism`` by the
steady-state GA), but every field is validated whatever the algorithm.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

from totter.errors import InputError
from totter.ga.initialisation import INITIALISATIONS
from totter.ga.operators.crossover import CROSSOVERS, check_probability
from totter.ga.operators.mutation import CREEP_MODES, MUTATIONS, PAPER_MUTATIONS
from totter.ga.operators.real import operators_for
from totter.ga.operators.replacement import REPLACEMENTS
from totter.ga.operators.selection import SELECTIONS
from totter.gaits.registry import REPRESENTATIONS
from totter.units import SEEDING_MAX_UPDATES

#: Algorithm names (the registry itself is ``totter.ga.ALGORITHMS``).
ALGORITHM_NAMES = ("steady-state", "generational", "cellular", "cma-es")
#: Cellular neighbourhoods: von Neumann (N, S, W, E) and Moore (the 8 around).
NEIGHBOURHOODS = ("von-neumann", "moore")
#: How a cell chooses its mate among its neighbours.
MATE_CHOICES = ("fittest", "tournament", "random")
#: When a cellular child takes its cell.
CELL_REPLACEMENTS = ("always", "better-than-current", "better-than-both")
#: Cellular update order: all cells at once per generation, or in place row by row.
CELL_UPDATES = ("synchronous", "asynchronous")


class GAConfigError(InputError):
    """A GA configuration problem; the message names the field."""


def _choice(name: str, value: object, valid: Any) -> None:
    if not isinstance(value, str) or value not in valid:
        raise GAConfigError(f"unknown {name} {value!r} (valid: {', '.join(valid)})")


#: The fields that name one of a set of choices, checked in this order.
_CHOICES: dict[str, Any] = {
    "algorithm": ALGORITHM_NAMES,
    "representation": REPRESENTATIONS,
    "init": INITIALISATIONS,
    "selection": SELECTIONS,
    "replacement": REPLACEMENTS,
    "duration_creep": CREEP_MODES,
    "neighbourhood": NEIGHBOURHOODS,
    "mate_choice": MATE_CHOICES,
    "cell_update": CELL_UPDATES,
    "cell_replacement": CELL_REPLACEMENTS,
}


def _int(name: str, value: object, low: int) -> None:
    if isinstance(value, bool) or not isinstance(value, int):
        raise GAConfigError(f"{name} must be an integer, got {value!r}")
    if value < low:
        raise GAConfigError(f"{name} must be at least {low}, got {value}")


def _prob(name: str, value: object) -> None:
    try:
        check_probability(name, value)
    except ValueError as exc:
        raise GAConfigError(str(exc)) from None


def _names(name: str, value: object, registry: dict[str, Any]) -> None:
    if isinstance(value, str) or not isinstance(value, (tuple, list)) or not value:
        raise GAConfigError(f"{name} must be a non-empty list of names, got {value!r}")
    for v in value:
        _choice(name[:-1] if name.endswith("s") else name, v, registry)


def _range(name: str, value: object) -> None:
    if (
        not isinstance(value, (tuple, list))
        or len(value) != 2
        or any(isinstance(v, bool) or not isinstance(v, (int, float)) for v in value)
        or not all(math.isfinite(v) for v in value)
    ):
        raise GAConfigError(f"{name} must be a pair of finite numbers, got {value!r}")


@dataclass(frozen=True)
class GAConfig:
    """Everything that defines a GA (besides its random generator and budget).

    Defaults are the paper's; the original code's choices are options (noted).

    Attributes:
        algorithm: ``"steady-state"``, ``"generational"``, ``"cellular"`` or ``"cma-es"``
            (CMA-ES: real-valued genomes only).
        representation: Gait representation name (see ``totter.gaits.REPRESENTATIONS``).
        population: Population size N (25).
        init: ``"random"`` or ``"seeded"`` (Seeding(M, N) with M = ``pool``).
        pool: Seeding pool size M (500).
        seeding_max_updates: Seeding evaluation limit in updates (600 = 20 game s).
        seeding_counts: Whether seeding evaluations count toward the budget (False).
        selection: Parent selection (``"tournament"``; also ``"roulette"``, ``"random"``).
        tournament_size: ``None`` = population / 4 (the paper); the original used 5.
        crossovers: Crossover operators chosen with equal probability.
        crossover_probability: Chance two parents are crossed (0.9), else copied.
        mutations: Mutation operators chosen with equal probability per mutated child.
        mutation_probability: Chance a child is mutated (0.15), when not dynamic.
        duration_creep: For Bitmask-Duration: ``"operator"`` (creep is one more equally
            likely operator), ``"extra"`` (creep after the chosen operator too), ``"off"``.
        creep_sd_ms: Standard deviation of the duration creep (25 ms).
        dynamic_mutation: Use m(t) (``dynamic_mutation_range``, 1.0 -> 0.15) instead of
            ``mutation_probability``.
        dynamic_mutation_range: m at t = 0 and at t = T.
        replacement: Steady-state replacement rule (``"worst-k"``; ``"dynamic"``).
        replacement_k: k for ``"worst-k"`` (5).
        dynamic_replacement: Shorthand for ``replacement="dynamic"`` (the paper's P_r).
        dynamic_alpha_range: alpha at t = 0 and at t = T (0.5 -> 2.0).
        children_per_step: Steady-state children asked for per step (2: one pair; larger
            values make batches for parallel evaluation, see ``SteadyStateGA``).
        elitism: Generational GA: the best this many survive each generation (0).
        grid_shape: Cellular grid (rows, cols); ``None`` = a square of the population.
        neighbourhood: Cellular neighbourhood (``"von-neumann"``; ``"moore"``).
        mate_choice: Cellular mate choice (``"fittest"`` neighbour; ``"tournament"`` of
            ``tournament_size`` or 2 neighbours; ``"random"``).
        cell_update: ``"synchronous"`` (the paper's generational cellular GA: every cell
            makes a child from the previous grid, then the grid is replaced) or
            ``"asynchronous"`` (the original code: in place, row by row).
        cell_replacement: When a child takes its cell: ``"always"`` (the paper's
            generational model), ``"better-than-current"``, or ``"better-than-both"``
            parents (the original code).
    """

    algorithm: str = "steady-state"
    representation: str = "bitmask"
    population: int = 25
    init: str = "random"
    pool: int = 500
    seeding_max_updates: int = SEEDING_MAX_UPDATES
    seeding_counts: bool = False
    selection: str = "tournament"
    tournament_size: int | None = None
    crossovers: tuple[str, ...] = ("cut-and-splice", "two-point")
    crossover_probability: float = 0.9
    mutations: tuple[str, ...] = PAPER_MUTATIONS
    mutation_probability: float = 0.15
    duration_creep: str = "operator"
    creep_sd_ms: float = 25.0
    dynamic_mutation: bool = False
    dynamic_mutation_range: tuple[float, float] = (1.0, 0.15)
    replacement: str = "worst-k"
    replacement_k: int = 5
    dynamic_replacement: bool = False
    dynamic_alpha_range: tuple[float, float] = (0.5, 2.0)
    children_per_step: int = 2
    elitism: int = 0
    grid_shape: tuple[int, int] | None = None
    neighbourhood: str = "von-neumann"
    mate_choice: str = "fittest"
    cell_update: str = "synchronous"
    cell_replacement: str = "always"

    def __post_init__(self) -> None:
        """Validate every field; raise GAConfigError naming the bad one."""
        for name in ("crossovers", "mutations", "dynamic_mutation_range", "dynamic_alpha_range"):
            v = getattr(self, name)
            if isinstance(v, list):
                object.__setattr__(self, name, tuple(v))
        if isinstance(self.grid_shape, list):
            object.__setattr__(self, "grid_shape", tuple(self.grid_shape))
        for name, valid in _CHOICES.items():
            _choice(name, getattr(self, name), valid)
        _names("crossovers", self.crossovers, CROSSOVERS)
        _names("mutations", self.mutations, MUTATIONS)
        try:  # real-valued genomes (controllers) take the real-valued operators
            ops = operators_for(
                self.representation,
                self.crossovers,
                self.mutations,
                GAConfig.crossovers,
                GAConfig.mutations,
            )
        except ValueError as exc:
            raise GAConfigError(str(exc)) from None
        object.__setattr__(self, "crossovers", ops[0])
        object.__setattr__(self, "mutations", ops[1])
        if "creep" in self.mutations and self.representation != "bitmask-duration":
            raise GAConfigError(
                f"mutation 'creep' needs (letter, duration) genes; {self.representation} has none"
            )
        _int("population", self.population, 2)
        _int("pool", self.pool, 1)
        _int("seeding_max_updates", self.seeding_max_updates, 1)
        _int("replacement_k", self.replacement_k, 1)
        _int("children_per_step", self.children_per_step, 1)
        _int("elitism", self.elitism, 0)
        if self.tournament_size is not None:
            _int("tournament_size", self.tournament_size, 1)
            if self.tournament_size > self.population:
                raise GAConfigError(
                    f"tournament_size ({self.tournament_size}) exceeds the population "
                    f"({self.population})"
                )
        if self.replacement_k > self.population:
            raise GAConfigError(
                f"replacement_k ({self.replacement_k}) exceeds the population ({self.population})"
            )
        if self.elitism >= self.population:
            raise GAConfigError(
                f"elitism ({self.elitism}) must be below the population ({self.population})"
            )
        _prob("crossover_probability", self.crossover_probability)
        _prob("mutation_probability", self.mutation_probability)
        _range("dynamic_mutation_range", self.dynamic_mutation_range)
        for v in self.dynamic_mutation_range:
            _prob("dynamic_mutation_range", v)
        _range("dynamic_alpha_range", self.dynamic_alpha_range)
        if (
            isinstance(self.creep_sd_ms, bool)
            or not isinstance(self.creep_sd_ms, (int, float))
            or not self.creep_sd_ms > 0
            or not math.isfinite(self.creep_sd_ms)
        ):
            raise GAConfigError(f"creep_sd_ms must be a positive number, got {self.creep_sd_ms!r}")
        for name in ("seeding_counts", "dynamic_mutation", "dynamic_replacement"):
            if not isinstance(getattr(self, name), bool):
                raise GAConfigError(f"{name} must be true or false, got {getattr(self, name)!r}")
        if self.init == "seeded" and self.pool < self.population:
            raise GAConfigError(
                f"pool (M = {self.pool}) must be at least the population (N = {self.population})"
            )
        if self.algorithm == "cellular":
            self.grid()

    @property
    def replacement_rule(self) -> str:
        """The effective steady-state replacement rule name."""
        return "dynamic" if self.dynamic_replacement else self.replacement

    def grid(self) -> tuple[int, int]:
        """The cellular grid (rows, cols) for this population.

        Raises:
            GAConfigError: If the population cannot form the grid.
        """
        if self.grid_shape is None:
            side = math.isqrt(self.population)
            if side * side != self.population:
                raise GAConfigError(
                    f"a population of {self.population} cannot form a square grid; "
                    "use a square number (e.g. 25) or give grid_shape = (rows, cols)"
                )
            return side, side
        shape = self.grid_shape
        if (
            not isinstance(shape, tuple)
            or len(shape) != 2
            or any(isinstance(v, bool) or not isinstance(v, int) or v < 1 for v in shape)
        ):
            raise GAConfigError(f"grid_shape must be two positive integers, got {shape!r}")
        if shape[0] * shape[1] != self.population:
            raise GAConfigError(
                f"grid_shape {shape[0]}x{shape[1]} holds {shape[0] * shape[1]} cells, "
                f"not the population of {self.population}"
            )
        return shape

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict of every field."""
        out = dataclasses.asdict(self)
        for k, v in out.items():
            if isinstance(v, tuple):
                out[k] = list(v)
        return out

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> GAConfig:
        """Build from a dict, rejecting unknown keys."""
        names = [f.name for f in dataclasses.fields(cls)]
        unknown = sorted(set(data) - set(names))
        if unknown:
            raise GAConfigError(f"unknown GA option {unknown[0]!r} (valid: {', '.join(names)})")
        return cls(**data)

    def replace(self, **changes: Any) -> GAConfig:
        """A validated copy with some fields changed."""
        return dataclasses.replace(self, **changes)
