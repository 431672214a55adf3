"""Operators for fixed-length real-valued genomes (the feedback controllers).

- :class:`BlendCrossover` (``"blend"``, BLX-alpha): each child gene is drawn uniformly from
  the parents' interval widened by ``alpha`` times its width on each side.
- :class:`GaussianMutation` (``"gaussian"``): every gene gets N(0, sd) added, with ``sd``
  the representation's ``mutation_sd`` (0.1 if it has none).

The letter operators that change a genome's length (cut-and-splice, insertion, deletion)
do not apply to these genomes; :func:`operators_for` picks and checks the operators a
configuration uses for a representation. Two-point crossover keeps lengths, so it works on
both kinds.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, ClassVar

import numpy as np

from totter.errors import InputError
from totter.ga.operators.crossover import Crossover
from totter.ga.operators.mutation import Mutation

Genome = list[Any]

#: Operators valid for fixed-length real-valued genomes.
REAL_CROSSOVER_NAMES: tuple[str, ...] = ("blend", "two-point")
REAL_MUTATION_NAMES: tuple[str, ...] = ("gaussian",)


class BlendCrossover(Crossover):
    """BLX-alpha crossover of two equal-length real genomes.

    Args:
        alpha: How far beyond the parents' interval a gene may fall, as a fraction of
            its width (0.5, the usual choice).
    """

    name: ClassVar[str] = "blend"

    def __init__(self, alpha: float = 0.5) -> None:
        if isinstance(alpha, bool) or not isinstance(alpha, (int, float)) or alpha < 0:
            raise InputError(f"blend alpha must be a non-negative number, got {alpha!r}")
        self.alpha = float(alpha)

    def cross(
        self, a: Sequence[Any], b: Sequence[Any], rng: np.random.Generator
    ) -> tuple[Genome, Genome]:
        """Two children, each gene uniform in the widened parents' interval."""
        if len(a) != len(b) or not a:
            raise InputError("blend crossover needs two non-empty genomes of the same length")
        x, y = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
        u = rng.uniform(-self.alpha, 1.0 + self.alpha, size=(2, x.size))
        c1, c2 = x + u[0] * (y - x), x + u[1] * (y - x)
        return [float(v) for v in c1], [float(v) for v in c2]


class GaussianMutation(Mutation):
    """Add N(0, sd) to every gene; ``sd`` is ``rep.mutation_sd`` (default 0.1)."""

    name: ClassVar[str] = "gaussian"

    def mutate(self, genome: Sequence[Any], rep: Any, rng: np.random.Generator) -> Genome:
        """A copy with Gaussian noise on every gene."""
        sd = float(getattr(rep, "mutation_sd", 0.1))
        x = np.asarray(genome, dtype=np.float64)
        return [float(v) for v in x + rng.normal(0.0, sd, size=x.size)]


#: The real-valued operators, to be merged into the operator registries.
REAL_CROSSOVERS: dict[str, type[Crossover]] = {BlendCrossover.name: BlendCrossover}
REAL_MUTATIONS: dict[str, type[Mutation]] = {GaussianMutation.name: GaussianMutation}


def is_real_valued(representation: str) -> bool:
    """Whether a registered representation has fixed-length real-valued genomes."""
    from totter.gaits.registry import REPRESENTATIONS

    cls = REPRESENTATIONS.get(representation)
    return bool(getattr(cls, "real_valued", False))


def operators_for(
    representation: str,
    crossovers: tuple[str, ...],
    mutations: tuple[str, ...],
    paper_crossovers: tuple[str, ...],
    paper_mutations: tuple[str, ...],
) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """The operators a GA uses for ``representation``.

    For a real-valued representation, the paper's default operators are replaced by the
    representation's own defaults (``default_crossovers`` / ``default_mutations``), and any
    operator that does not keep a real genome's length raises ValueError. For letter
    representations the real-valued operators raise ValueError. Otherwise the operators
    pass through unchanged.
    """
    from totter.gaits.registry import REPRESENTATIONS

    cls = REPRESENTATIONS.get(representation)
    if getattr(cls, "real_valued", False):
        if tuple(crossovers) == tuple(paper_crossovers):
            crossovers = tuple(getattr(cls, "default_crossovers", REAL_CROSSOVER_NAMES))
        if tuple(mutations) == tuple(paper_mutations):
            mutations = tuple(getattr(cls, "default_mutations", REAL_MUTATION_NAMES))
        bad = [c for c in crossovers if c not in REAL_CROSSOVER_NAMES]
        bad += [m for m in mutations if m not in REAL_MUTATION_NAMES]
        if bad:
            raise InputError(
                f"operator {bad[0]!r} does not apply to the real-valued {representation} "
                f"genomes (crossovers: {', '.join(REAL_CROSSOVER_NAMES)}; mutations: "
                f"{', '.join(REAL_MUTATION_NAMES)})"
            )
        return tuple(crossovers), tuple(mutations)
    bad = [c for c in crossovers if c in REAL_CROSSOVERS]
    bad += [m for m in mutations if m in REAL_MUTATIONS]
    if bad:
        raise InputError(
            f"operator {bad[0]!r} is for real-valued genomes, not {representation} genomes"
        )
    return tuple(crossovers), tuple(mutations)
