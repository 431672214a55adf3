"""Mutation operators: uniform replacement, insertion, swap, deletion, duration creep.

Each operator changes one gene of a copy of the genome (the original is not modified)
and never returns an empty genome: deletion and swap leave a one-gene genome as it is.
The paper's mutation step (:class:`MutationScheme`) applies, with probability p per
child, one operator chosen uniformly among the configured ones.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, ClassVar

import numpy as np

from totter.errors import InputError
from totter.ga.operators.crossover import check_probability
from totter.gaits.base import Representation

Genome = list[Any]


class Mutation:
    """Base class: ``mutate(genome, representation, rng) -> new genome``."""

    name: ClassVar[str] = ""
    #: Whether the operator needs (letter, duration) genes.
    needs_durations: ClassVar[bool] = False

    def mutate(
        self, genome: Sequence[Any], rep: Representation, rng: np.random.Generator
    ) -> Genome:
        """A mutated copy of ``genome``."""
        raise NotImplementedError


class GeneEdit(Mutation):
    """A mutation that edits one gene of a copy of the genome, in place (``_edit``)."""

    def mutate(
        self, genome: Sequence[Any], rep: Representation, rng: np.random.Generator
    ) -> Genome:
        """A copy of ``genome`` with one gene edited (the genome itself is not modified)."""
        genes = list(genome)
        self._edit(genes, rep, rng)
        return genes

    def _edit(self, genes: Genome, rep: Representation, rng: np.random.Generator) -> None:
        raise NotImplementedError


class UniformReplacement(GeneEdit):
    """Change one gene's letter to a different letter drawn uniformly (duration kept)."""

    name: ClassVar[str] = "replacement"

    def _edit(self, genes: Genome, rep: Representation, rng: np.random.Generator) -> None:
        i = int(rng.integers(len(genes)))
        current = rep.letter(genes[i])
        others = [c for c in rep.alphabet if c != current]
        if others:
            genes[i] = rep.with_letter(genes[i], others[int(rng.integers(len(others)))])


class Insertion(GeneEdit):
    """Insert a random gene (drawn as the initial genes are) at one of the len + 1 positions."""

    name: ClassVar[str] = "insertion"

    def _edit(self, genes: Genome, rep: Representation, rng: np.random.Generator) -> None:
        genes.insert(int(rng.integers(len(genes) + 1)), rep.random_gene(rng))


class Swap(GeneEdit):
    """Swap two genes at distinct uniform positions (no change for one gene)."""

    name: ClassVar[str] = "swap"

    def _edit(self, genes: Genome, rep: Representation, rng: np.random.Generator) -> None:
        if len(genes) >= 2:
            i, j = (int(x) for x in rng.choice(len(genes), size=2, replace=False))
            genes[i], genes[j] = genes[j], genes[i]


class Deletion(GeneEdit):
    """Delete one gene at a uniform position (no change for one gene: never empty)."""

    name: ClassVar[str] = "deletion"

    def _edit(self, genes: Genome, rep: Representation, rng: np.random.Generator) -> None:
        if len(genes) >= 2:
            del genes[int(rng.integers(len(genes)))]


class DurationCreep(GeneEdit):
    """Gaussian creep of one pair's duration: d + N(0, sd), rounded, kept >= 50 ms.

    Args:
        sd_ms: Standard deviation of the creep, in ms (default 25, the spread of the
            initial durations; the paper does not give one).

    Raises:
        InputError: From ``mutate``, for a representation without durations.
    """

    name: ClassVar[str] = "creep"
    needs_durations: ClassVar[bool] = True

    def __init__(self, sd_ms: float = 25.0) -> None:
        if isinstance(sd_ms, bool) or not isinstance(sd_ms, (int, float)) or not sd_ms > 0:
            raise InputError(f"creep sd_ms must be a positive number, got {sd_ms!r}")
        self.sd_ms = float(sd_ms)

    def _edit(self, genes: Genome, rep: Representation, rng: np.random.Generator) -> None:
        if not rep.has_durations:
            raise InputError(f"duration creep needs a duration representation, not {rep.name}")
        i = int(rng.integers(len(genes)))
        ms = rep.duration(genes[i]) + rng.normal(0.0, self.sd_ms)  # type: ignore[attr-defined]
        genes[i] = rep.with_duration(genes[i], ms)  # type: ignore[attr-defined]


#: Registry of mutation operators, keyed by their config name.
MUTATIONS: dict[str, type[Mutation]] = {
    cls.name: cls for cls in (UniformReplacement, Insertion, Swap, Deletion, DurationCreep)
}
#: The paper's four operators, chosen with equal probability.
PAPER_MUTATIONS: tuple[str, ...] = ("replacement", "insertion", "swap", "deletion")
#: How duration creep joins the mutation step for duration genomes.
CREEP_MODES: tuple[str, ...] = ("operator", "extra", "off")


class MutationScheme:
    """The paper's mutation step for one representation.

    Args:
        representation: The genomes' representation.
        operators: Registry names chosen among with equal probability.
        creep: For a duration representation: ``"operator"`` (default) adds duration creep
            as one more equally likely operator; ``"extra"`` applies creep after the chosen
            operator as well; ``"off"`` never creeps. Ignored for other representations.
        creep_sd_ms: The creep's standard deviation, in ms.

    The probability is passed per call, so dynamic schedules can vary it.
    """

    def __init__(
        self,
        representation: Representation,
        operators: Sequence[str] = PAPER_MUTATIONS,
        creep: str = "operator",
        creep_sd_ms: float = 25.0,
    ) -> None:
        if isinstance(operators, str) or not operators:
            raise InputError("mutation operators must be a non-empty list of names")
        if creep not in CREEP_MODES:
            raise InputError(f"unknown creep mode {creep!r} (valid: {', '.join(CREEP_MODES)})")
        self.rep = representation
        ops: list[Mutation] = []
        for name in operators:
            if name not in MUTATIONS:
                raise InputError(f"unknown mutation {name!r} (valid: {', '.join(MUTATIONS)})")
            cls = MUTATIONS[name]
            if cls.needs_durations and not representation.has_durations:
                raise InputError(
                    f"mutation {name!r} needs (letter, duration) genes; "
                    f"{representation.name} has none"
                )
            ops.append(DurationCreep(creep_sd_ms) if cls is DurationCreep else cls())
        self.extra: Mutation | None = None
        if representation.has_durations and "creep" not in operators:
            if creep == "operator":
                ops.append(DurationCreep(creep_sd_ms))
            elif creep == "extra":
                self.extra = DurationCreep(creep_sd_ms)
        self.operators = ops

    def __call__(
        self, genome: Sequence[Any], probability: float, rng: np.random.Generator
    ) -> Genome:
        """With ``probability``, a mutated copy; otherwise an unchanged copy."""
        p = check_probability("mutation probability", probability)
        if rng.random() >= p:
            return list(genome)
        op = self.operators[int(rng.integers(len(self.operators)))]
        out = op.mutate(genome, self.rep, rng)
        if self.extra is not None:
            out = self.extra.mutate(out, self.rep, rng)
        return out
