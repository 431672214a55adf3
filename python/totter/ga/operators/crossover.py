"""Crossover of two variable-length genomes: cut-and-splice and two-point.

Both operators work gene by gene, so they apply unchanged to letter genomes and to
(letter, duration) genomes, never split a pair, never return an empty child, and
cope with genomes of a single gene. Parents are not modified.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, ClassVar

import numpy as np

from totter.errors import InputError

Genome = list[Any]


def _cut(n: int, rng: np.random.Generator) -> int:
    """A cut point strictly inside a genome of n >= 2 genes, else 0 or 1."""
    if n >= 2:
        return int(rng.integers(1, n))
    return int(rng.integers(0, 2))


class Crossover:
    """Base class: ``cross(a, b, rng) -> (child1, child2)``."""

    name: ClassVar[str] = ""

    def cross(
        self, a: Sequence[Any], b: Sequence[Any], rng: np.random.Generator
    ) -> tuple[Genome, Genome]:
        """Two children of parents ``a`` and ``b``."""
        raise NotImplementedError


class GeneCrossover(Crossover):
    """A crossover that works gene by gene, on parents of any lengths but not empty."""

    def cross(
        self, a: Sequence[Any], b: Sequence[Any], rng: np.random.Generator
    ) -> tuple[Genome, Genome]:
        """Two children of parents ``a`` and ``b``.

        Raises:
            InputError: If either parent is empty.
        """
        if not a or not b:
            raise InputError("cannot cross an empty genome")
        return self._children(a, b, rng)

    def _children(
        self, a: Sequence[Any], b: Sequence[Any], rng: np.random.Generator
    ) -> tuple[Genome, Genome]:
        raise NotImplementedError


class CutAndSplice(GeneCrossover):
    """Single-point cut-and-splice: each parent gets its own cut point.

    With cuts ``i`` in ``a`` and ``j`` in ``b`` the children are ``a[:i] + b[j:]`` and
    ``b[:j] + a[i:]``, so lengths change while the total is kept. Cuts are strictly
    inside a parent of two or more genes; for a one-gene parent the cut is before or
    after it, redrawn until neither child is empty.
    """

    name: ClassVar[str] = "cut-and-splice"

    def _children(
        self, a: Sequence[Any], b: Sequence[Any], rng: np.random.Generator
    ) -> tuple[Genome, Genome]:
        while True:
            i, j = _cut(len(a), rng), _cut(len(b), rng)
            c1, c2 = list(a[:i]) + list(b[j:]), list(b[:j]) + list(a[i:])
            if c1 and c2:
                return c1, c2


class TwoPoint(GeneCrossover):
    """Two-point crossover at positions shared by both parents.

    Draws ``i < j`` in ``0 .. min(len(a), len(b))`` and swaps the segments
    ``a[i:j]`` and ``b[i:j]``; lengths are kept and the swapped segment is never empty,
    so it works down to one-gene parents.
    """

    name: ClassVar[str] = "two-point"

    def _children(
        self, a: Sequence[Any], b: Sequence[Any], rng: np.random.Generator
    ) -> tuple[Genome, Genome]:
        m = min(len(a), len(b))
        i, j = sorted(int(x) for x in rng.choice(m + 1, size=2, replace=False))
        c1 = list(a[:i]) + list(b[i:j]) + list(a[j:])
        c2 = list(b[:i]) + list(a[i:j]) + list(b[j:])
        return c1, c2


#: Registry of crossover operators, keyed by their config name.
CROSSOVERS: dict[str, type[Crossover]] = {cls.name: cls for cls in (CutAndSplice, TwoPoint)}


class CrossoverScheme:
    """The paper's crossover step: with probability p, one operator chosen uniformly.

    Args:
        operators: Registry names to choose among with equal probability.
        probability: Chance of crossing; otherwise copies of the parents pass on.
    """

    def __init__(
        self,
        operators: Sequence[str] = ("cut-and-splice", "two-point"),
        probability: float = 0.9,
    ) -> None:
        if isinstance(operators, str) or not operators:
            raise InputError("crossover operators must be a non-empty list of names")
        for name in operators:
            if name not in CROSSOVERS:
                raise InputError(f"unknown crossover {name!r} (valid: {', '.join(CROSSOVERS)})")
        self.operators = [CROSSOVERS[name]() for name in operators]
        self.probability = check_probability("crossover probability", probability)

    def __call__(
        self, a: Sequence[Any], b: Sequence[Any], rng: np.random.Generator
    ) -> tuple[Genome, Genome]:
        """Two children (copies of the parents when no crossover happens)."""
        if rng.random() < self.probability:
            op = self.operators[int(rng.integers(len(self.operators)))]
            return op.cross(a, b, rng)
        return list(a), list(b)


def check_probability(what: str, value: object) -> float:
    """Return ``value`` as a float, or raise ValueError unless it is a number in [0, 1]."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise InputError(f"{what} must be a number in [0, 1], got {value!r}")
    v = float(value)
    if not 0.0 <= v <= 1.0:
        raise InputError(f"{what} must be in [0, 1], got {value!r}")
    return v
