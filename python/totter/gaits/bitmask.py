"""Representation 3, Bitmask: a string over A-P, each letter a full key state held 150 ms.

The letters map to key sets exactly as the paper's Table I: reading the bits Q W O P,
A = 1111 (all four keys), B = 1110, ..., H = 1000, I = 0111, ..., P = 0000 (no key).
With the mask bits Q = 8, W = 4, O = 2, P = 1 that is ``mask = 15 - index`` (A = 15, P = 0).

Timing: letter ``i`` holds its state over [150i, 150(i+1)) ms, so update ``k`` uses
letter ``floor(2k / 9) mod L``: letters last 5, 4, 5, 4, ... updates. A genome of L
letters loops every 4.5 L updates; the schedule holds 4.5 L updates for even L and 9 L
(two passes) for odd L. Consecutive equal letters simply keep the keys down.
"""

from __future__ import annotations

from typing import ClassVar

from totter.gaits.base import Genome, KeySchedule, Representation, schedule_from_segments

#: Table I of the paper: letter -> key mask (Q=8, W=4, O=2, P=1).
BITMASK_TABLE: dict[str, int] = {chr(ord("A") + i): 15 - i for i in range(16)}
#: How long each letter's state is held, in milliseconds.
HOLD_MS = 150


def mask_to_keys(mask: int) -> str:
    """The keys of a mask as a string in Q W O P order, e.g. 10 -> ``"QO"``."""
    return "".join(k for k, b in zip("QWOP", (8, 4, 2, 1), strict=True) if mask & b)


class Bitmask(Representation):
    """Bitmask sequences: letters A-P (Table I), each state held 150 ms."""

    name: ClassVar[str] = "bitmask"
    alphabet: ClassVar[tuple[str, ...]] = tuple(BITMASK_TABLE)

    def decode(self, genome: Genome) -> KeySchedule:
        """Hold each letter's Table I key state for 150 ms, in a loop."""
        self.validate(genome)
        return schedule_from_segments([BITMASK_TABLE[c] for c in genome], [HOLD_MS] * len(genome))
