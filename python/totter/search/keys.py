"""The keys a search presses: the nine distinct key effects and segments of them.

The game gives Q priority over W and O over P (``EFFECTIVE_MASKS``), so of the 16 masks
only nine act differently: none, Q, W, O, P and the four thigh-calf pairs
(``totter.game.KEY_EFFECTS``, smallest first: 0, P, O, W, W+P, W+O, Q, Q+P, Q+O). A
search chooses among those, each held for a segment of updates.
"""

from __future__ import annotations

import numpy as np

from totter.game import KEY_EFFECTS


def held(masks: np.ndarray, length: int) -> np.ndarray:
    """Each mask held for ``length`` updates: (n,) or (n, k) masks to (n, k * length)."""
    m = np.atleast_2d(np.asarray(masks, dtype=np.uint8))
    return np.repeat(m, length, axis=1)


def random_segments(rng: np.random.Generator, rows: int, segments: int, length: int) -> np.ndarray:
    """``rows`` random key sequences of ``segments`` segments of ``length`` updates each."""
    choice = rng.integers(0, len(KEY_EFFECTS), size=(rows, segments))
    return held(KEY_EFFECTS[choice], length)


def repeat_tail(history: np.ndarray, period: int, length: int) -> np.ndarray | None:
    """The last ``period`` keys of ``history`` repeated to ``length`` updates.

    A running gait is periodic, so "go on doing what got you here" is the look-ahead
    that best tells a stride that lasts from one about to fall. ``None`` when the
    history is shorter than the period.
    """
    if len(history) < period or period < 1:
        return None
    return np.resize(history[-period:], length).astype(np.uint8)
