"""Fitness functions of a run's outcome: the paper's F(distance, minutes) and alternatives.

Every function takes the distance run (the game's score in metres) and the game
seconds on the game's timer at the end of the run (fall, finish or time limit), plus an
optional ``finished`` flag, and returns a float where higher is better.

The evaluation time limits (1350 updates = 45 s, the paper's runs, and 600 = 20 s for
seeding) are ``totter.game.DEFAULT_MAX_UPDATES`` and ``SEEDING_MAX_UPDATES``.
"""

from __future__ import annotations

import math
from collections.abc import Callable

from totter.errors import InputError
from totter.units import TRACK_LENGTH_M

#: The paper's distance threshold for the speed bonus, in metres.
SPEED_BONUS_THRESHOLD_M = 10.0
#: Fitness given to an evaluation that failed (error or NaN); below any real outcome
#: (the game's distance cannot go below about -3.4 m), so it never becomes the best.
WORST_FITNESS = -1000.0


def _check(distance_m: float, game_seconds: float) -> tuple[float, float]:
    d, s = float(distance_m), float(game_seconds)
    if not math.isfinite(d):
        raise InputError(f"distance must be a finite number of metres, got {distance_m!r}")
    if not math.isfinite(s) or s < 0:
        raise InputError(f"game_seconds must be finite and >= 0, got {game_seconds!r}")
    return d, s


def paper_fitness(distance_m: float, game_seconds: float, *, finished: bool | None = None) -> float:
    """The paper's F: distance below 10 m, else distance + distance / minutes.

    Args:
        distance_m: Distance at the end of the run, in metres.
        game_seconds: The game timer at the end of the run; minutes = game_seconds / 60.
        finished: Unused (accepted so every fitness function takes the same arguments).

    Returns:
        The fitness. A run at or beyond 10 m gets a speed bonus in metres per minute.

    Raises:
        ValueError: For a non-finite distance, or game seconds that are negative, not
            finite, or zero at 10 m or more.
    """
    d, s = _check(distance_m, game_seconds)
    if d < SPEED_BONUS_THRESHOLD_M:
        return d
    if s <= 0:
        raise InputError("game_seconds must be positive for a distance of 10 m or more")
    return d + d / (s / 60.0)


def distance_fitness(
    distance_m: float, game_seconds: float, *, finished: bool | None = None
) -> float:
    """Plain distance in metres (used to rank the seeding pool)."""
    d, _ = _check(distance_m, game_seconds)
    return d


def finish_time_fitness(
    distance_m: float, game_seconds: float, *, finished: bool | None = None
) -> float:
    """Time-to-finish objective: faster finishes score higher, any finish beats no finish.

    An unfinished run scores its distance (below 100); a finished run scores
    ``100 + 6000 / game_seconds`` (100 plus its average speed over the track in metres
    per minute), which decreases with the finish time and is always above 100.

    Args:
        distance_m: Distance at the end of the run, in metres.
        game_seconds: The game timer at the end of the run.
        finished: Whether the run finished; ``None`` means distance >= 100 m.
    """
    d, s = _check(distance_m, game_seconds)
    done = d >= TRACK_LENGTH_M if finished is None else bool(finished)
    if not done:
        return min(d, TRACK_LENGTH_M)
    if s <= 0:
        raise InputError("game_seconds must be positive for a finished run")
    return TRACK_LENGTH_M + TRACK_LENGTH_M * 60.0 / s


#: Signature shared by the fitness functions.
FitnessFunction = Callable[..., float]

#: Registry of fitness functions, keyed by their config name.
FITNESS: dict[str, FitnessFunction] = {
    "paper": paper_fitness,
    "distance": distance_fitness,
    "finish-time": finish_time_fitness,
}


def get_fitness(name: str | FitnessFunction) -> FitnessFunction:
    """The fitness function called ``name`` (a callable passes through).

    Raises:
        ValueError: For an unknown name, listing the valid ones.
    """
    if callable(name):
        return name
    try:
        return FITNESS[name]
    except (KeyError, TypeError):
        raise InputError(f"unknown fitness {name!r} (valid: {', '.join(FITNESS)})") from None


def race_key(
    finished: bool, distance_m: float | None, game_seconds: float | None
) -> tuple[int, float, float]:
    """How a race ranks a run: the sort key (smaller first) every ranking of runs uses.

    A finished run ranks by its finish time (the game seconds at its finish), ahead of
    every unfinished one; unfinished runs rank by distance, the farther first, and then
    by time, the sooner first. An unknown or non-finite value ranks last within its
    group. Fitness plays no part: the paper's fitness rewards distance, and a run's
    distance at the finish (torso x / 10) varies with its pose, so a faster finish can
    score lower.

    Args:
        finished: Whether the run crossed the finish line.
        distance_m: Its distance (the game's score) at its end.
        game_seconds: The game seconds at its end (its finish time if finished).

    Example:
        >>> runs = [(False, 60.0, 45.0), (True, 97.8, 42.27), (True, 100.0, 42.97)]
        >>> sorted(runs, key=lambda r: race_key(*r))[0]
        (True, 97.8, 42.27)
    """
    seconds = _finite_or(game_seconds, math.inf)
    if finished:
        return (0, seconds, -_finite_or(distance_m, -math.inf))
    return (1, -_finite_or(distance_m, -math.inf), seconds)


def _finite_or(x: float | None, default: float) -> float:
    try:
        value = float(x)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return default
    return value if math.isfinite(value) else default
