"""What a search optimises: the finish time under the game's own rule, shaped before it.

A finished run (the left foot landing past 100 m after the 98.9 m jump rule, as the
engine decides) is worth :data:`FINISH_VALUE` minus its finish update, so any finish beats
any unfinished run and an earlier finish beats a later one. An unfinished run is worth how
far its torso is (world units), less a penalty when it has fallen: a search compares
states at the same game time, so distance then is speed.
"""

from __future__ import annotations

import numpy as np

from totter.game import PARTS

#: Value of finishing at update 0 (a finish at update u is worth this minus u).
FINISH_VALUE = 1.0e6
#: Subtracted from a fallen run's distance (world units): a fall ends the race.
FALL_PENALTY = 1.0e3
#: Index of the torso in a features array.
TORSO = PARTS.index("torso")


def state_values(status: np.ndarray, updates: np.ndarray, features: np.ndarray) -> np.ndarray:
    """The value of each continued game (higher is better).

    Args:
        status: ``"running"``, ``"fallen"`` or ``"finished"`` per game.
        updates: Update count per game.
        features: (n, 12, 6) part states.

    Returns:
        float64 (n,): ``FINISH_VALUE - updates`` when finished, else the torso's x, less
        ``FALL_PENALTY`` when fallen.
    """
    x = np.asarray(features, dtype=np.float64)[:, TORSO, 0].copy()
    status = np.asarray(status)
    x[status == "fallen"] -= FALL_PENALTY
    done = status == "finished"
    x[done] = FINISH_VALUE - np.asarray(updates, dtype=np.float64)[done]
    return x
