"""What a search optimises: the finish time under the game's own rule, shaped before it.

A finished run (the left foot landing past 100 m after the 98.9 m jump rule, as the
engine decides) is worth :data:`FINISH_VALUE` minus its finish update, so any finish beats
any unfinished run and an earlier finish beats a later one. An unfinished run is worth how
far its torso is (world units), less a penalty when it has fallen and less again when its
torso is down on the track (posture): a search compares states at the same game time, so
distance then is speed, and a runner on its knees is about to stall however far it got.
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
#: Torso height (world y, which grows downward) past which a runner is down on the
#: track: in a run the torso stays above about y = 2; a runner that drops onto the
#: fallen hurdle and slides it along sits near y = 6 and barely moves on.
LOW_TORSO_Y = 3.0
#: World units of distance a low torso costs per unit of y past :data:`LOW_TORSO_Y`.
LOW_TORSO_PENALTY = 10.0


def state_values(status: np.ndarray, updates: np.ndarray, features: np.ndarray) -> np.ndarray:
    """The value of each continued game (higher is better).

    Args:
        status: ``"running"``, ``"fallen"`` or ``"finished"`` per game.
        updates: Update count per game.
        features: (n, 12, 6) part states.

    Returns:
        float64 (n,): ``FINISH_VALUE - updates`` when finished, else the torso's x, less
        ``LOW_TORSO_PENALTY`` per unit of y below ``LOW_TORSO_Y`` and ``FALL_PENALTY``
        when fallen.
    """
    torso = np.asarray(features, dtype=np.float64)[:, TORSO]
    x = torso[:, 0] - LOW_TORSO_PENALTY * np.maximum(torso[:, 1] - LOW_TORSO_Y, 0.0)
    status = np.asarray(status)
    x[status == "fallen"] -= FALL_PENALTY
    done = status == "finished"
    x[done] = FINISH_VALUE - np.asarray(updates, dtype=np.float64)[done]
    return x
