"""The ask/tell core shared by every GA.

A GA is built from a :class:`~totter.ga.config.GAConfig`, an explicit
``numpy.random.Generator`` and a budget (in evaluations). The public loop is::

    ga = SteadyStateGA(config, rng, budget=1000)
    while not ga.done:
        genomes = ga.ask()
        evaluator = seed_evaluator if ga.phase == "seeding" else main_evaluator
        ga.tell(genomes, evaluator.evaluate(genomes))

or simply ``ga.run(evaluator)``. Phases: ``"seeding"`` (Seeding only: the pool, to be
scored by the seeding evaluator), ``"initial"`` (the initial population), then
``"evolving"``. Subclasses implement the private hooks :meth:`_ask_step` and
:meth:`_tell_step`; all randomness comes from the one generator, so the same config,
seed and evaluation results give the same ``ask()`` batches, which lets a killed run be
resumed by replaying its stored evaluations.

``tell`` takes, per genome, either an object with a ``fitness`` attribute (an
``Evaluation``; its ``distance`` is recorded when present) or a plain number. A NaN
fitness is treated as ``WORST_FITNESS``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any, ClassVar

import numpy as np

from totter.errors import InputError
from totter.fitness import WORST_FITNESS
from totter.ga.config import GAConfig, GAConfigError
from totter.ga.history import History
from totter.ga.initialisation import (
    INITIALISATIONS,
    Initialisation,
    RandomInitialisation,
    Seeding,
    SeedingStats,
)
from totter.ga.operators.crossover import CrossoverScheme
from totter.ga.operators.mutation import MutationScheme
from totter.ga.operators.selection import SELECTIONS, Selection, TournamentSelection
from totter.ga.schedules import LinearSchedule
from totter.gaits.base import Genome, Representation
from totter.gaits.registry import get_representation

#: Called as ``callback(index, genome, evaluation)``.
EvaluationCallback = Callable[[int, Any, Any], None]


def as_generator(rng: object) -> np.random.Generator:
    """``rng`` if it is a Generator; an int seed gives ``default_rng(seed)``."""
    if isinstance(rng, np.random.Generator):
        return rng
    if isinstance(rng, (int, np.integer)) and not isinstance(rng, bool) and rng >= 0:
        return np.random.default_rng(int(rng))
    raise TypeError(f"rng must be a numpy.random.Generator or a seed, got {type(rng).__name__}")


def fitness_of(evaluation: object) -> float:
    """The fitness of an evaluation (or a number); NaN becomes WORST_FITNESS."""
    f = float(getattr(evaluation, "fitness", evaluation))  # type: ignore[arg-type]
    return WORST_FITNESS if math.isnan(f) else f


def _distance_of(evaluation: object) -> float:
    d = getattr(evaluation, "distance", math.nan)
    try:
        return float(d)
    except (TypeError, ValueError):
        return math.nan


class GeneticAlgorithm:
    """Base class of the GAs: the ask/tell protocol, budget, initialisation and history.

    Args:
        config: The GA configuration.
        rng: The random generator (or an int seed).
        budget: Evaluations allowed (may be given later to :meth:`run`). The initial
            population's evaluations count; seeding evaluations count only if
            ``config.seeding_counts``.
        representation: A representation instance to use instead of
            ``config.representation`` (e.g. one with non-default options).
        initial_genomes: Genomes that take the last places of the initial population
            (at most the population size), for example a search's run as a
            Bitmask-Duration genome (``load_gait(run_file).genome``).

    Attributes:
        history: The :class:`~totter.ga.history.History` being recorded.
        used: Budget evaluations used so far.
    """

    name: ClassVar[str] = ""

    def __init__(
        self,
        config: GAConfig,
        rng: np.random.Generator | int,
        budget: int | None = None,
        representation: Representation | None = None,
        initial_genomes: Sequence[Genome] | None = None,
    ) -> None:
        if not isinstance(config, GAConfig):
            raise TypeError(f"config must be a GAConfig, got {type(config).__name__}")
        if config.algorithm != self.name:
            raise GAConfigError(
                f"config.algorithm is {config.algorithm!r} but this is the {self.name!r} GA"
            )
        self.config = config
        self.rng = as_generator(rng)
        self.rep = representation or get_representation(config.representation)
        self.initial_genomes = self._check_initial(initial_genomes)
        sel_cls = SELECTIONS[config.selection]
        self.selection: Selection = (
            TournamentSelection(config.tournament_size)
            if sel_cls is TournamentSelection
            else sel_cls()
        )
        self.crossover = CrossoverScheme(config.crossovers, config.crossover_probability)
        self.mutation = MutationScheme(
            self.rep, config.mutations, config.duration_creep, config.creep_sd_ms
        )
        self._mutation_schedule = (
            LinearSchedule(*config.dynamic_mutation_range) if config.dynamic_mutation else None
        )
        init_cls = INITIALISATIONS[config.init]
        self.initialisation: Initialisation = (
            Seeding(config.pool, config.seeding_max_updates, counted=config.seeding_counts)
            if init_cls is Seeding
            else RandomInitialisation()
        )
        self.population: list[Genome] = []
        self.fitness = np.zeros(0)
        self.history = History()
        self.used = 0
        self.budget: int | None = None
        self._phase = "seeding" if self.initialisation.seeded else "initial"
        self._pending: list[Genome] | None = None
        self._best: tuple[Genome, float] | None = None
        self._step_t = 0
        self._setup()
        if budget is not None:
            self.set_budget(budget)

    def _check_initial(self, genomes: Sequence[Genome] | None) -> list[Genome]:
        if genomes is None:
            return []
        genomes = list(genomes)
        if len(genomes) > self.config.population:
            raise GAConfigError(
                f"{len(genomes)} initial genomes for a population of {self.config.population}"
            )
        for i, g in enumerate(genomes):
            try:
                self.rep.validate(g)
            except ValueError as exc:
                raise GAConfigError(f"initial genome {i}: {exc}") from None
        return genomes

    # ------------------------------------------------------------ budget
    def set_budget(self, budget: int) -> None:
        """Set the budget (before the run starts, or to the same value)."""
        if isinstance(budget, bool) or not isinstance(budget, (int, np.integer)):
            raise GAConfigError(f"budget must be an integer number of evaluations, got {budget!r}")
        budget = int(budget)
        need = self.config.population
        if self.initialisation.seeded and self.config.seeding_counts:
            need += self.config.pool
        if budget < need:
            raise GAConfigError(
                f"budget ({budget}) must cover at least the initial evaluations ({need})"
            )
        if self.budget is not None and budget != self.budget and self.used > 0:
            raise GAConfigError("the budget cannot change once the run has started")
        self.budget = budget

    @property
    def phase(self) -> str:
        """``"seeding"``, ``"initial"``, ``"evolving"`` or ``"done"``."""
        if self._phase == "evolving" and self.done:
            return "done"
        return self._phase

    @property
    def done(self) -> bool:
        """Whether the budget is used up."""
        return self.budget is not None and self.used >= self.budget

    @property
    def remaining(self) -> int:
        """Budget evaluations left."""
        if self.budget is None:
            raise GAConfigError("no budget set")
        return self.budget - self.used

    def mutation_rate(self, t: float) -> float:
        """Mutation probability at time ``t`` (evaluations): fixed, or m(t) if dynamic."""
        if self._mutation_schedule is None:
            return self.config.mutation_probability
        return self._mutation_schedule(t, self._horizon())

    def _horizon(self) -> int:
        if self.budget is None:
            raise GAConfigError("dynamic schedules need a budget (T); give budget=...")
        return self.budget

    @property
    def best(self) -> tuple[Genome, float]:
        """The best genome evaluated so far and its fitness."""
        if self._best is None:
            raise InputError("nothing evaluated yet")
        return self._best

    # ----------------------------------------------------------- ask/tell
    def ask(self) -> list[Genome]:
        """The next batch of genomes to evaluate (empty once the budget is used).

        In the ``"seeding"`` phase the batch is the seeding pool, to be evaluated by the
        seeding evaluator; otherwise by the main evaluator.
        """
        if self.budget is None:
            raise GAConfigError("set a budget before asking (budget=... or set_budget)")
        if self._pending is not None:
            raise RuntimeError("ask() called twice without tell()")
        if self._phase == "seeding":
            batch = self.initialisation.pool(self.rep, self.config.population, self.rng)
        elif self._phase == "initial":
            if not self.population:
                self.population = self.initialisation.pool(
                    self.rep, self.config.population, self.rng
                )
            # Given genomes (e.g. a search's run as Bitmask-Duration) take the last
            # places, after the initialisation (random, or the seeding's pick) has drawn
            # from the generator as usual.
            given = self.initial_genomes
            if given:
                self.population[len(self.population) - len(given) :] = given
            batch = list(self.population)
        else:
            if self.done:
                return []
            self._step_t = self.used
            batch = self._ask_step(self.remaining)
            if not 1 <= len(batch) <= self.remaining:
                raise RuntimeError(f"{self.name}: bad batch size {len(batch)}")
        self._pending = batch
        return list(batch)

    def tell(self, genomes: Sequence[Genome], evaluations: Sequence[Any]) -> None:
        """Report the evaluations of the genomes the last :meth:`ask` returned."""
        if self._pending is None:
            raise RuntimeError("tell() without a pending ask()")
        if len(genomes) != len(self._pending) or len(evaluations) != len(self._pending):
            raise InputError(
                f"tell() needs the {len(self._pending)} genomes asked and one evaluation each"
            )
        if any(list(g) != list(p) for g, p in zip(genomes, self._pending, strict=True)):
            raise InputError("tell() got genomes that differ from the ones asked")
        batch = self._pending
        self._pending = None
        fits = [fitness_of(e) for e in evaluations]
        if self._phase == "seeding":
            self._tell_seeding(batch, fits)
            return
        start = len(self.history)
        for g, f, e in zip(batch, fits, evaluations, strict=True):
            self.used += 1
            if self._best is None or f > self._best[1]:
                self._best = (g, f)
            h = self.history
            h.evaluations.append(self.used)
            h.fitness.append(f)
            h.distance.append(_distance_of(e))
            h.best_fitness.append(self._best[1])
            h.best_genome.append(self._best[0])
            h.mean_fitness.append(math.nan)
        if self._phase == "initial":
            self.fitness = np.asarray(fits, dtype=np.float64)
            self.history.initial_best_fitness = float(self.fitness.max())
            self.history.initial_mean_fitness = float(self.fitness.mean())
            dists = [d for d in self.history.distance[start:] if not math.isnan(d)]
            self.history.initial_best_distance = max(dists) if dists else math.nan
            self._phase = "evolving"
            self._start()
        else:
            self._tell_step(batch, fits)
        mean = float(np.mean(self.fitness))
        for i in range(start, len(self.history)):
            self.history.mean_fitness[i] = mean
        self.history.final_population = list(self.population)
        self.history.final_fitness = [float(x) for x in self.fitness]

    def _tell_seeding(self, pool: list[Genome], fits: list[float]) -> None:
        n = self.config.population
        f = np.asarray(fits, dtype=np.float64)
        keep = Seeding.keep(f, n)
        self.population = [pool[i] for i in keep]
        if self.config.seeding_counts:
            self.used += len(pool)
        init = self.initialisation
        assert isinstance(init, Seeding)
        self.history.seeding = SeedingStats(
            pool_size=len(pool),
            kept=n,
            evaluations=len(pool),
            counted=self.config.seeding_counts,
            max_updates=init.max_updates,
            pool_best=float(f.max()),
            pool_mean=float(f.mean()),
            kept_worst=float(f[keep].min()),
            kept_mean=float(f[keep].mean()),
        )
        self._phase = "initial"

    def run(
        self,
        evaluator: Any,
        budget: int | None = None,
        on_evaluation: EvaluationCallback | None = None,
        *,
        seed_evaluator: Any | None = None,
        on_seed_evaluation: EvaluationCallback | None = None,
    ) -> History:
        """Ask, evaluate and tell until the budget is used.

        Args:
            evaluator: Has ``evaluate(genomes) -> list`` of evaluations (or numbers).
            budget: Evaluations allowed (if not given to the constructor).
            on_evaluation: Called as ``(index, genome, evaluation)`` for every budget
                evaluation in order (index 0-based, budget evaluations only).
            seed_evaluator: Scores the seeding pool; by default
                ``evaluator.variant(fitness="distance", max_updates=seeding_max_updates)``.
            on_seed_evaluation: Called as ``(index, genome, evaluation)`` per seeding
                evaluation.

        Returns:
            The history.
        """
        if budget is not None:
            self.set_budget(budget)
        if self.budget is None:
            raise GAConfigError("run() needs a budget")
        index = 0
        while not self.done:
            phase = self._phase
            genomes = self.ask()
            if phase == "seeding":
                ev = seed_evaluator or self._seed_evaluator(evaluator)
                evals = list(ev.evaluate(genomes))
                if on_seed_evaluation is not None:
                    for i, (g, e) in enumerate(zip(genomes, evals, strict=True)):
                        on_seed_evaluation(i, g, e)
            else:
                evals = list(evaluator.evaluate(genomes))
                if len(evals) == len(genomes) and on_evaluation is not None:
                    for g, e in zip(genomes, evals, strict=True):
                        on_evaluation(index, g, e)
                        index += 1
            if len(evals) != len(genomes):
                raise RuntimeError(
                    f"the evaluator returned {len(evals)} results for {len(genomes)} genomes"
                )
            self.tell(genomes, evals)
        return self.history

    def _seed_evaluator(self, evaluator: Any) -> Any:
        init = self.initialisation
        assert isinstance(init, Seeding)
        variant = getattr(evaluator, "variant", None)
        if variant is None:
            raise GAConfigError(
                "seeded initialisation needs a seed_evaluator, or an evaluator with variant()"
            )
        return variant(fitness=init.fitness, max_updates=init.max_updates)

    # ----------------------------------------------------------- helpers
    def _select(self) -> Genome:
        return self.population[self.selection.select(self.fitness, self.rng)]

    def _breed(self, n: int, t: int) -> list[Genome]:
        """``n`` children: pairs of selected parents, crossed, then each maybe mutated."""
        rate = self.mutation_rate(t)
        children: list[Genome] = []
        while len(children) < n:
            a, b = self._select(), self._select()
            for child in self.crossover(a, b, self.rng):
                children.append(self.mutation(child, rate, self.rng))
        return children[:n]

    # ------------------------------------------------------------- hooks
    def _setup(self) -> None:
        """Called at the end of construction (algorithm-specific parts)."""

    def _start(self) -> None:
        """Called once the initial population is evaluated."""

    def _ask_step(self, limit: int) -> list[Genome]:
        """The children of one step (1 .. ``limit`` of them)."""
        raise NotImplementedError

    def _tell_step(self, genomes: list[Genome], fitness: list[float]) -> None:
        """Fold one step's evaluated children into the population."""
        raise NotImplementedError
