"""The observation and action sets shared by the environments and the native controllers.

The observation is computed natively (``totter._engine.observe_bodies``), by the very
function the engine's policy loop uses, so an environment and an evolved controller see
the same numbers. It has :data:`OBS_DIM` = 85 entries, each clipped to
``[-OBS_CLIP, OBS_CLIP]`` (= 10); scales are chosen so a normal run stays within about
±3. World units, +y down, velocities per physics second; parts in ``totter.game.PARTS``
order:

========================  ===========================================================
index                     value
========================  ===========================================================
0                         torso height, ``(TRACK_Y - y) / 10`` (``totter.game.TRACK_Y``)
1, 2                      sin, cos of the torso angle
3, 4                      torso ``vx / 10``, ``vy / 10``
5                         torso ``omega / 5``
6 + 7(p-1) + 0, 1         part p's x, y relative to the torso's, ``/ 5`` (p = 1..11)
6 + 7(p-1) + 2, 3         sin, cos of part p's angle
6 + 7(p-1) + 4, 5         part p's vx, vy relative to the torso's, ``/ 10``
6 + 7(p-1) + 6            part p's ``omega / 5``
83, 84                    clock: sin, cos of ``2 pi updates / period``
========================  ===========================================================

The clock lets a feedback controller keep a rhythm; its period is an option of the
environment (``clock_period``, game seconds) and a gene of a controller genome.
"""

from __future__ import annotations

import numpy as np

from totter import _engine
from totter.game import EFFECTIVE_MASKS, KEY_EFFECTS, PARTS, UPDATES_PER_SECOND

#: Entries in an observation.
OBS_DIM: int = int(_engine.OBS_DIM)
#: Every observation entry lies in [-OBS_CLIP, OBS_CLIP].
OBS_CLIP: float = float(_engine.OBS_CLIP)


def _names() -> tuple[str, ...]:
    names = ["torso.height", "torso.sin", "torso.cos", "torso.vx", "torso.vy", "torso.omega"]
    for part in PARTS[1:]:
        names += [
            f"{part}.dx",
            f"{part}.dy",
            f"{part}.sin",
            f"{part}.cos",
            f"{part}.dvx",
            f"{part}.dvy",
            f"{part}.omega",
        ]
    names += ["clock.sin", "clock.cos"]
    return tuple(names)


#: A short name for every observation entry, in order.
OBSERVATION_NAMES: tuple[str, ...] = _names()
assert len(OBSERVATION_NAMES) == OBS_DIM

#: The 16 key subsets: action ``a`` of ``Discrete(16)`` holds the mask ``a``
#: (Q = 8, W = 4, O = 2, P = 1).
KEY_MASKS: tuple[int, ...] = tuple(range(16))
#: The 9 distinct effects (Q beats W, O beats P), ascending: ``totter.game.KEY_EFFECTS``.
EFFECT_MASKS: tuple[int, ...] = tuple(int(m) for m in KEY_EFFECTS)
#: Action sets by option name.
ACTION_SETS: dict[str, tuple[int, ...]] = {"keys": KEY_MASKS, "effects": EFFECT_MASKS}


def observe(bodies: np.ndarray, updates: int, clock_period: float = 1.0) -> np.ndarray:
    """The observation of a state, as float64 (the environments return it as float32).

    Args:
        bodies: (12, 6) float64 part states (``Game.bodies``).
        updates: The game's update counter (drives the clock).
        clock_period: Clock period in game seconds.

    Returns:
        A float64 array of :data:`OBS_DIM` values.
    """
    arr = np.ascontiguousarray(bodies, dtype=np.float64)
    return _engine.observe_bodies(arr, int(updates), float(clock_period) * UPDATES_PER_SECOND)


def effective_mask(mask: int) -> int:
    """The canonical mask with the same effect (Q beats W, O beats P)."""
    return int(EFFECTIVE_MASKS[mask])
