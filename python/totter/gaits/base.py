"""Key schedules and the abstract gait representation.

Timing model (shared by every representation): a genome describes a key state
``s(t)`` as a function of continuous game time ``t`` (in milliseconds), played
in a loop from ``t = 0``. The game reads the keys once per update; update ``k``
(0-based) happens at game time ``k / 30`` s, so it holds the keys ``s(k * 1000 / 30)``.
A state that spans the window ``[t0, t0 + d)`` therefore covers exactly the updates
``k`` with ``t0 <= k * 100 / 3 < t0 + d`` (computed in exact integer arithmetic as
``3 * t0 <= 100 * k < 3 * (t0 + d)``).

A genome loop of ``D`` ms is usually not a whole number of updates (a 150 ms gene is
4.5 updates), so :class:`KeySchedule` stores the shortest whole number of updates after
which the sampled pattern repeats: ``3 * D / gcd(100, 3 * D)`` updates, which spans
``passes = 100 / gcd(100, D)`` passes of the genome (1 or 2 for 150 ms genes; at most
100 for arbitrary millisecond durations). Looping that array, as the engine does,
reproduces the continuous-time loop exactly at every update.
"""

from __future__ import annotations

import abc
import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, ClassVar, TypeAlias

import numpy as np

from totter.errors import InputError
from totter.units import KEY_BITS

#: The paper's shortest gap between key presses, in milliseconds.
MIN_PRESS_GAP_MS = 50

#: One gene: a letter, or a (letter, duration in ms) pair for Bitmask-Duration.
Gene: TypeAlias = "str | tuple[str, int]"
#: A genome: a plain Python list of genes.
Genome: TypeAlias = list[Any]


def _frozen_masks(values: object, what: str) -> np.ndarray:
    arr = np.array(values, copy=True)
    if arr.ndim != 1:
        raise InputError(f"{what} must be 1-D, got shape {arr.shape}")
    if arr.size and not np.issubdtype(arr.dtype, np.integer):
        raise InputError(f"{what} must hold integer key masks, got dtype {arr.dtype}")
    if arr.size and (arr.min() < 0 or arr.max() > 15):
        raise InputError(f"{what} holds masks outside 0-15 (Q=8, W=4, O=2, P=1)")
    arr = arr.astype(np.uint8)
    arr.setflags(write=False)
    return arr


_EMPTY_MASKS = np.zeros(0, np.uint8)
_EMPTY_MASKS.setflags(write=False)


@dataclass(frozen=True, eq=False)
class KeySchedule:
    """Per-update key masks of a gait: an optional intro, then a loop.

    Attributes:
        masks: 1-D uint8, one key mask per update (Q=8, W=4, O=2, P=1) for one period
            of the loop; the engine repeats it. Read-only.
        intro: 1-D uint8 played once before ``masks`` starts looping (empty for every
            representation except Keyup-Keydown, whose first pass starts with all keys up
            while later passes start in the state the previous pass ended in). Read-only.
        passes: How many passes of the genome ``masks`` spans (see the module docstring).
        loop: False for a *run* (a whole schedule from spawn, as ``totter sprint`` writes):
            ``masks`` is then played once, after ``intro``, with no keys held after it.
    """

    masks: np.ndarray
    intro: np.ndarray = field(default_factory=lambda: np.zeros(0, np.uint8))
    passes: int = 1
    loop: bool = True

    def __post_init__(self) -> None:
        object.__setattr__(self, "masks", _frozen_masks(self.masks, "masks"))
        object.__setattr__(self, "intro", _frozen_masks(self.intro, "intro"))
        if self.masks.size == 0:
            raise InputError("a key schedule's loop must hold at least one update")
        if isinstance(self.passes, bool) or not isinstance(self.passes, (int, np.integer)):
            raise InputError(f"passes must be a positive integer, got {self.passes!r}")
        if self.passes < 1:
            raise InputError(f"passes must be a positive integer, got {self.passes}")
        if not isinstance(self.loop, (bool, np.bool_)):
            raise InputError(f"loop must be true or false, got {self.loop!r}")
        object.__setattr__(self, "loop", bool(self.loop))

    @classmethod
    def _of_valid(
        cls, masks: np.ndarray, passes: int, intro: np.ndarray | None = None
    ) -> KeySchedule:
        """A schedule of fresh uint8 arrays the caller owns and knows to be valid.

        Skips the copies and checks of the public constructor, which cost more than the
        rest of decoding a genome; :func:`schedule_from_segments` builds its arrays by
        indexing validated masks, so they need neither.
        """
        schedule = object.__new__(cls)
        masks.setflags(write=False)
        if intro is None:
            intro = _EMPTY_MASKS
        intro.setflags(write=False)
        object.__setattr__(schedule, "masks", masks)
        object.__setattr__(schedule, "intro", intro)
        object.__setattr__(schedule, "passes", int(passes))
        object.__setattr__(schedule, "loop", True)
        return schedule

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, KeySchedule):
            return NotImplemented
        return (
            np.array_equal(self.masks, other.masks)
            and np.array_equal(self.intro, other.intro)
            and self.passes == other.passes
            and self.loop == other.loop
        )

    def __hash__(self) -> int:
        return hash((self.masks.tobytes(), self.intro.tobytes(), self.passes, self.loop))

    def __len__(self) -> int:
        """Updates in one loop period."""
        return int(self.masks.size)

    def unrolled(self, n: int) -> np.ndarray:
        """The masks of the first ``n`` updates: the intro, then the loop repeated.

        A run (``loop`` False) is played once after the intro, then no keys (0).

        Args:
            n: Number of updates (at least 0).

        Returns:
            A new 1-D uint8 array of length ``n``.
        """
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 0:
            raise InputError(f"n must be a non-negative integer, got {n!r}")
        n = int(n)
        head = self.intro[:n]
        rest = n - head.size
        if not self.loop:
            tail = np.zeros(max(rest - self.masks.size, 0), np.uint8)
            return np.concatenate([head, self.masks[: max(rest, 0)], tail]).astype(np.uint8)
        reps = -(-rest // self.masks.size) if rest > 0 else 0
        return np.concatenate([head, np.tile(self.masks, reps)[:rest]]).astype(np.uint8)

    def for_rollout(self, max_updates: int) -> np.ndarray:
        """The shortest array that ``game.rollout(..., loop=True)`` plays identically.

        The loop itself when there is no intro and it fits in ``max_updates``, else (and
        always for a run) the first ``max_updates`` updates unrolled.
        """
        if self.loop and self.intro.size == 0 and self.masks.size <= max_updates:
            return self.masks
        return self.unrolled(max_updates)

    def to_json(self) -> dict[str, Any]:
        """A JSON-ready dict: ``masks``, ``intro``, ``passes`` (and ``loop`` false for a run)."""
        out: dict[str, Any] = {
            "masks": [int(m) for m in self.masks],
            "intro": [int(m) for m in self.intro],
            "passes": int(self.passes),
        }
        if not self.loop:
            out["loop"] = False
        return out

    @classmethod
    def from_json(cls, obj: object) -> KeySchedule:
        """Inverse of :meth:`to_json`; a bare list is read as ``masks``."""
        if isinstance(obj, list):
            return cls(np.array(obj, dtype=np.int64))
        if not isinstance(obj, dict) or "masks" not in obj:
            raise InputError("a key schedule must be a list of masks or a dict with 'masks'")
        return cls(
            np.array(obj["masks"], dtype=np.int64),
            np.array(obj.get("intro", []), dtype=np.int64),
            int(obj.get("passes", 1)),
            obj.get("loop", True),
        )


def loop_period(total_ms: int) -> tuple[int, int]:
    """The sampled period of a loop of ``total_ms`` milliseconds.

    Returns:
        ``(updates, passes)``: the shortest whole number of updates after which the
        pattern repeats, and how many genome passes that is.
    """
    g = math.gcd(100, 3 * total_ms)
    return 3 * total_ms // g, 100 // math.gcd(100, total_ms)


def sample_segments(
    masks: Sequence[int], durations_ms: Sequence[int], start: int, stop: int
) -> np.ndarray:
    """Sample a looped sequence of held key states at updates ``start .. stop - 1``.

    Args:
        masks: The key mask of each segment.
        durations_ms: Each segment's duration in whole milliseconds (positive).
        start: First update (0-based; update ``k`` is at time ``k * 100 / 3`` ms).
        stop: One past the last update.

    Returns:
        uint8 masks, one per update: update ``k`` gets the segment whose window
        ``[t0, t0 + d)`` (in the looped timeline) contains ``k * 100 / 3`` ms.
    """
    idx = _segment_index(tuple(int(d) for d in durations_ms), int(start), int(stop))
    return np.asarray(masks, dtype=np.uint8)[idx]


@functools.lru_cache(maxsize=4096)
def _segment_index(durations_ms: tuple[int, ...], start: int, stop: int) -> np.ndarray:
    """Which segment each update ``start .. stop - 1`` falls in (read-only).

    Cached: a GA decodes many genomes with the same durations (every Bitmask genome
    of a length shares one), and this is most of the cost of decoding.
    """
    ends3 = 3 * np.cumsum(np.asarray(durations_ms, dtype=np.int64))
    total3 = int(ends3[-1])
    k = np.arange(start, stop, dtype=np.int64)
    pos3 = (100 * k) % total3
    idx = np.searchsorted(ends3, pos3, side="right")
    idx.setflags(write=False)
    return idx


def schedule_from_segments(
    masks: Sequence[int],
    durations_ms: Sequence[int],
    first_pass_masks: Sequence[int] | None = None,
) -> KeySchedule:
    """Build the :class:`KeySchedule` of looped segments (see the module docstring).

    Args:
        masks: Key mask held during each segment, in every pass (or in every pass after
            the first when ``first_pass_masks`` is given).
        durations_ms: Duration of each segment in whole milliseconds.
        first_pass_masks: The masks of the first pass, if it differs from later ones.
    """
    for group in (masks, first_pass_masks):
        if group is not None and len(group) and (min(group) < 0 or max(group) > 15):
            raise InputError("segment masks must lie in 0-15 (Q=8, W=4, O=2, P=1)")
    total = sum(int(d) for d in durations_ms)
    period, passes = loop_period(total)
    if first_pass_masks is None or list(first_pass_masks) == list(masks):
        return KeySchedule._of_valid(sample_segments(masks, durations_ms, 0, period), passes)
    # Updates whose time lies in the first pass: 100 k < 3 total.
    n_intro = -(-3 * total // 100)
    intro = sample_segments(first_pass_masks, durations_ms, 0, n_intro)
    loop = sample_segments(masks, durations_ms, n_intro, n_intro + period)
    return KeySchedule._of_valid(loop, passes, intro)


@functools.lru_cache(maxsize=64)
def _letter_set(alphabet: tuple[str, ...]) -> frozenset[str]:
    """The alphabet as a set, for quick membership tests."""
    return frozenset(alphabet)


def letters_to_mask(keys: str) -> int:
    """The mask of a set of key letters, e.g. ``"QO"`` -> 10."""
    return sum(KEY_BITS[c] for c in set(keys))


class Representation(abc.ABC):
    """A gait encoding: alphabet, random genomes, validation, JSON form and decoding.

    Subclasses set :attr:`name` and :attr:`alphabet` and implement :meth:`decode`.
    Genomes are plain lists of genes (one letter each, or ``(letter, ms)`` pairs when
    :attr:`has_durations` is true).

    Attributes:
        name: Registry name.
        alphabet: The letters a gene may use.
        has_durations: Whether genes are (letter, duration ms) pairs.
        min_length: Shortest random genome (the paper's k in [20, 40]).
        max_length: Longest random genome.
    """

    name: ClassVar[str] = ""
    alphabet: ClassVar[tuple[str, ...]] = ()
    has_durations: ClassVar[bool] = False
    min_length: ClassVar[int] = 20
    max_length: ClassVar[int] = 40

    # ----------------------------------------------------------------- genes
    def letter(self, gene: Any) -> str:
        """The letter of a gene."""
        return gene

    def with_letter(self, gene: Any, letter: str) -> Any:
        """A copy of ``gene`` with its letter replaced."""
        return letter

    def random_letter(self, rng: np.random.Generator) -> str:
        """A letter drawn uniformly from the alphabet."""
        return self.alphabet[int(rng.integers(len(self.alphabet)))]

    def random_gene(self, rng: np.random.Generator) -> Any:
        """A gene drawn as :meth:`random` draws each gene."""
        return self.random_letter(rng)

    def random(self, rng: np.random.Generator) -> Genome:
        """A random genome per the paper: k ~ U{20..40} genes, each drawn uniformly.

        Args:
            rng: The random generator to draw from.
        """
        k = int(rng.integers(self.min_length, self.max_length + 1))
        return [self.random_gene(rng) for _ in range(k)]

    # ------------------------------------------------------------ validation
    def validate(self, genome: object) -> None:
        """Raise ValueError naming the problem if ``genome`` is not a valid genome."""
        # Every evaluation validates its genome more than once: a valid genome of
        # plain genes takes the quick check, anything else the one that names the fault.
        if type(genome) is list and genome and self._plainly_valid(genome):
            return
        if not isinstance(genome, list):
            raise InputError(f"a {self.name} genome must be a list, got {type(genome).__name__}")
        if not genome:
            raise InputError(f"a {self.name} genome must not be empty")
        for i, gene in enumerate(genome):
            self._validate_gene(i, gene)

    def _plainly_valid(self, genome: list) -> bool:
        """Whether every gene is a plain ``str`` of the alphabet (a quick, sufficient test)."""
        return all(type(g) is str for g in genome) and self._letters().issuperset(genome)

    def _letters(self) -> frozenset[str]:
        """The alphabet as a set (cached per alphabet)."""
        return _letter_set(self.alphabet)

    def _validate_gene(self, i: int, gene: object) -> None:
        if not isinstance(gene, str) or gene not in self.alphabet:
            raise InputError(
                f"gene {i} of a {self.name} genome is {gene!r}; "
                f"valid letters: {' '.join(self.alphabet)}"
            )

    # ------------------------------------------------------------------ JSON
    def to_json(self, genome: Genome) -> list:
        """The JSON form: a list of letters (or [letter, ms] pairs)."""
        self.validate(genome)
        return list(genome)

    def from_json(self, obj: object) -> Genome:
        """Parse and validate the JSON form; ValueError for a malformed genome."""
        genome = list(obj) if isinstance(obj, list) else obj
        self.validate(genome)
        return genome  # type: ignore[return-value]

    # -------------------------------------------------------------- decoding
    @abc.abstractmethod
    def decode(self, genome: Genome) -> KeySchedule:
        """The genome's key schedule (validated first)."""

    def __repr__(self) -> str:
        return f"{type(self).__name__}()"
