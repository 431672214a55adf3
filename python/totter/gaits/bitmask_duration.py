"""Representation 4, Bitmask-Duration: (letter, duration ms) pairs, letters as in Bitmask.

Each pair holds the Table I key state of its letter for ``duration`` milliseconds
(an integer, at least 50 ms, the paper's minimum gap between key presses; at most
:data:`MAX_DURATION_MS`, a sanity limit). Random genes draw the duration from
N(150, 25) ms, rounded to whole ms and clipped into that range.

Timing: pair ``i`` covers [T_i, T_i + d_i) ms with T_i the sum of the earlier
durations, so update ``k`` uses the pair whose window holds ``k * 100 / 3`` ms (looped
over the total D ms). The schedule holds ``3D / gcd(100, 3D)`` updates, which is
``100 / gcd(100, D)`` passes of the genome (see :mod:`totter.gaits.base`).
"""

from __future__ import annotations

import numbers
from typing import Any, ClassVar

import numpy as np

from totter.errors import InputError
from totter.gaits.base import (
    MIN_PRESS_GAP_MS,
    Genome,
    KeySchedule,
    Representation,
    schedule_from_segments,
)
from totter.gaits.bitmask import BITMASK_TABLE

#: Shortest allowed duration of a pair, in ms.
MIN_DURATION_MS = MIN_PRESS_GAP_MS
#: Longest allowed duration of a pair, in ms (one game minute; a sanity limit).
MAX_DURATION_MS = 60_000
#: Mean and standard deviation of a random duration, in ms (the paper's N(150, 25)).
DURATION_MEAN_MS = 150.0
DURATION_SD_MS = 25.0


def clip_duration(ms: float) -> int:
    """Round to whole ms and clip into [MIN_DURATION_MS, MAX_DURATION_MS]."""
    return int(min(MAX_DURATION_MS, max(MIN_DURATION_MS, round(ms))))


class BitmaskDuration(Representation):
    """Bitmask-Duration sequences: ``(letter, ms)`` pairs, ms in [50, 60000]."""

    name: ClassVar[str] = "bitmask-duration"
    alphabet: ClassVar[tuple[str, ...]] = tuple(BITMASK_TABLE)
    has_durations: ClassVar[bool] = True
    min_duration: ClassVar[int] = MIN_DURATION_MS
    max_duration: ClassVar[int] = MAX_DURATION_MS

    def letter(self, gene: Any) -> str:
        """The letter of a (letter, ms) pair."""
        return gene[0]

    def with_letter(self, gene: Any, letter: str) -> Any:
        """The pair with its letter replaced (duration kept)."""
        return (letter, gene[1])

    def duration(self, gene: Any) -> int:
        """The duration of a pair, in ms."""
        return gene[1]

    def with_duration(self, gene: Any, ms: float) -> Any:
        """The pair with its duration set to ``ms`` (rounded and clipped)."""
        return (gene[0], clip_duration(ms))

    def random_duration(self, rng: np.random.Generator) -> int:
        """A duration from N(150, 25) ms, rounded and clipped to at least 50 ms."""
        return clip_duration(rng.normal(DURATION_MEAN_MS, DURATION_SD_MS))

    def random_gene(self, rng: np.random.Generator) -> Any:
        """A uniform letter with a N(150, 25) ms duration."""
        return (self.random_letter(rng), self.random_duration(rng))

    def _plainly_valid(self, genome: list) -> bool:
        """Whether every gene is a plain ``(str, int)`` pair in range (quick, sufficient)."""
        letters = self._letters()
        lo, hi = MIN_DURATION_MS, MAX_DURATION_MS
        return all(
            type(g) is tuple
            and len(g) == 2
            and type(g[0]) is str
            and g[0] in letters
            and type(g[1]) is int
            and lo <= g[1] <= hi
            for g in genome
        )

    def _validate_gene(self, i: int, gene: object) -> None:
        if not isinstance(gene, tuple) or len(gene) != 2:
            raise InputError(
                f"gene {i} of a {self.name} genome must be a (letter, ms) pair, got {gene!r}"
            )
        letter, ms = gene
        if not isinstance(letter, str) or letter not in self.alphabet:
            raise InputError(
                f"gene {i} of a {self.name} genome has letter {letter!r}; "
                f"valid letters: {' '.join(self.alphabet)}"
            )
        if isinstance(ms, bool) or not isinstance(ms, numbers.Integral):
            raise InputError(
                f"gene {i} of a {self.name} genome has duration {ms!r}; "
                "it must be an integer number of ms"
            )
        if not MIN_DURATION_MS <= ms <= MAX_DURATION_MS:
            raise InputError(
                f"gene {i} of a {self.name} genome has duration {ms} ms; "
                f"it must be in [{MIN_DURATION_MS}, {MAX_DURATION_MS}]"
            )

    def to_json(self, genome: Genome) -> list:
        """A list of ``[letter, ms]`` pairs."""
        self.validate(genome)
        return [[letter, int(ms)] for letter, ms in genome]

    def from_json(self, obj: object) -> Genome:
        """Parse ``[[letter, ms], ...]`` into a validated list of tuples."""
        if not isinstance(obj, list):
            raise InputError(
                f"a {self.name} genome must be a list of [letter, ms] pairs, "
                f"got {type(obj).__name__}"
            )
        genome = []
        for i, pair in enumerate(obj):
            if not isinstance(pair, (list, tuple)) or len(pair) != 2:
                raise InputError(
                    f"gene {i} of a {self.name} genome must be a [letter, ms] pair, got {pair!r}"
                )
            genome.append((pair[0], pair[1]))
        self.validate(genome)
        return genome

    def decode(self, genome: Genome) -> KeySchedule:
        """Hold each pair's Table I state for its duration, in a loop."""
        self.validate(genome)
        return schedule_from_segments(
            [BITMASK_TABLE[c] for c, _ in genome], [int(ms) for _, ms in genome]
        )
