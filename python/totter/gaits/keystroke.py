"""Representation 1, Keystroke: a string over {Q, W, O, P}, one key pressed alone per letter.

Timing: each letter presses its key alone for 150 ms, then releases every key for a
gap of ``release_ms`` (default 50 ms, the paper's shortest gap between key presses, so
two presses of the same key stay distinct). A letter therefore spans 200 ms = exactly 6
updates: letter ``i`` holds its key at updates ``6i .. 6i+4`` (times 200i ms up to
200i + 133.3 ms, inside the press window [200i, 200i + 150)) and no key at update
``6i + 5`` (200i + 166.7 ms). A genome of L letters loops every 6L updates.
"""

from __future__ import annotations

from typing import ClassVar

from totter.errors import InputError
from totter.gaits.base import (
    KEY_BITS,
    MIN_PRESS_GAP_MS,
    Genome,
    KeySchedule,
    Representation,
    schedule_from_segments,
)

#: How long each key is held, in milliseconds.
PRESS_MS = 150


class Keystroke(Representation):
    """Keystroke sequences: each letter = press that key alone 150 ms, then release.

    Args:
        release_ms: The all-keys-up gap after each press, in whole ms (at least 50,
            the paper's minimum gap between key presses).
    """

    name: ClassVar[str] = "keystroke"
    alphabet: ClassVar[tuple[str, ...]] = ("Q", "W", "O", "P")

    def __init__(self, release_ms: int = MIN_PRESS_GAP_MS) -> None:
        if isinstance(release_ms, bool) or not isinstance(release_ms, int):
            raise InputError(f"release_ms must be an integer, got {release_ms!r}")
        if release_ms < MIN_PRESS_GAP_MS:
            raise InputError(
                f"release_ms must be at least {MIN_PRESS_GAP_MS} ms "
                f"(the paper's minimum gap between key presses), got {release_ms}"
            )
        self.release_ms = release_ms

    def decode(self, genome: Genome) -> KeySchedule:
        """Press each letter's key alone for 150 ms, then release for ``release_ms``."""
        self.validate(genome)
        masks: list[int] = []
        durations: list[int] = []
        for letter in genome:
            masks += [KEY_BITS[letter], 0]
            durations += [PRESS_MS, self.release_ms]
        return schedule_from_segments(masks, durations)

    def __repr__(self) -> str:
        return f"Keystroke(release_ms={self.release_ms})"
