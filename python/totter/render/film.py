"""A run as the game showed it, state by state: what the pictures are drawn from.

A :class:`Film` holds, for every state of one game (index 0 = spawn, index k = after k
updates), the runner's bodies and what the game itself showed: its score, its camera,
the hurdle and the keys held. :func:`play_film` records one by stepping a
:class:`totter.game.Game` (so the score, camera and hurdle are the game's own);
:func:`film_from_trace` makes one from a bare trace, deriving the score and camera by the
game's rules and leaving the hurdle at rest.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from totter.errors import InputError
from totter.game import PARTS, TRACK_LENGTH_M, UPDATES_PER_SECOND, Game

_TORSO = PARTS.index("torso")
#: The camera's x range in pixels (the game clamps it).
_CAMERA_RANGE = (-1200.0, 20933.0)
#: The camera's x before the first update.
_SPAWN_CAMERA_X = -200.0


@dataclass(frozen=True)
class Film:
    """One game, state by state.

    Attributes:
        bodies: Float (n + 1, 12, 6): every part's state after each update.
        score: Float (n + 1,): the game's score (the distance it shows) at each state.
        camera_x: Float (n + 1,): the game's camera x in pixels.
        masks: Uint8 (n + 1,): the keys held in the update that led to each state (0 at
            spawn).
        hurdle: Float (n + 1, 2, 6), the hurdle's base and top, or None (drawn at rest).
        status: How the game ended: ``"finished"``, ``"fallen"``, or ``"timeout"`` (it
            was still running at the last state).
        label: A name for it (in a race).
    """

    bodies: np.ndarray
    score: np.ndarray
    camera_x: np.ndarray
    masks: np.ndarray
    hurdle: np.ndarray | None
    status: str
    label: str = ""

    @property
    def updates(self) -> int:
        """Updates the game lasted (its last state's index)."""
        return int(self.bodies.shape[0]) - 1

    def seconds(self, k: int) -> float:
        """The game's timer at state ``k``: updates / 30, stopped at the end."""
        return min(k, self.updates) / UPDATES_PER_SECOND

    def ended_by(self, k: int) -> bool:
        """Whether the game has finished or fallen at state ``k``."""
        return self.status in ("finished", "fallen") and k >= self.updates

    def finished_by(self, k: int) -> bool:
        """Whether the runner has crossed the finish at state ``k``."""
        return self.status == "finished" and k >= self.updates

    def at(self, k: int) -> int:
        """The state shown at update ``k``: the last one once the game is over."""
        return min(max(k, 0), self.updates)


def play_film(
    masks: np.ndarray, max_updates: int, *, pre_click_updates: int = 0, label: str = ""
) -> Film:
    """Play keys on a fresh game and record every state, until it ends or the limit.

    Args:
        masks: The key mask of each update (at least ``max_updates`` of them).
        max_updates: The limit.
        pre_click_updates: Updates before the first click (see :class:`totter.game.Game`).
        label: The film's name.

    Returns:
        The film; its outcome is the one :func:`totter.game.rollout` gives for the same
        keys (the engine is the same game, stepped one update at a time).
    """
    keys = np.asarray(masks, dtype=np.uint8)
    if keys.ndim != 1 or keys.size < max_updates:
        raise InputError(f"need one mask per update ({max_updates}), got shape {keys.shape}")
    game = Game(pre_click_updates=pre_click_updates)
    bodies, hurdle, score, camera, held = [game.bodies], [game.hurdle], [], [], [0]
    score.append(game.distance)
    camera.append(game.camera_x)
    for k in range(max_updates):
        if game.ended:
            break
        game.step(int(keys[k]))
        bodies.append(game.bodies)
        hurdle.append(game.hurdle)
        score.append(game.distance)
        camera.append(game.camera_x)
        held.append(int(keys[k]))
    status = game.status if game.ended else "timeout"
    return Film(
        bodies=np.array(bodies),
        score=np.array(score),
        camera_x=np.array(camera),
        masks=np.array(held, dtype=np.uint8),
        hurdle=np.array(hurdle),
        status=status,
        label=label,
    )


def shown_score(torso_x: float) -> float:
    """The score the game shows while it runs: torso x / 10, rounded as the game rounds.

    The game rounds the torso's x half up to a whole unit (a tenth of a metre); at a fall
    or a finish the score is the contact point's instead (the outcome's distance).
    """
    return math.floor(torso_x + 0.5) / 10.0 if math.isfinite(torso_x) else 0.0


def film_from_trace(
    trace: np.ndarray,
    n_updates: int | None = None,
    *,
    status: str = "timeout",
    distance: float | None = None,
    masks: np.ndarray | None = None,
    label: str = "",
) -> Film:
    """A film from a bare trace (``rollout(trace=True)``), the hurdle left at rest.

    Args:
        trace: Float (T + 1, 12, 6) of states (NaN after the end).
        n_updates: Updates the run lasted (default: the last finite state).
        status: How it ended (``rollout``'s status).
        distance: The game's score at the end (``rollout``'s distance); default: the
            score the game shows while running.
        masks: The keys of each update, if known.
        label: The film's name.
    """
    tr = np.asarray(trace, dtype=np.float64)
    if tr.ndim != 3 or tr.shape[1:] != (len(PARTS), 6):
        raise InputError(f"a trace must have shape (T + 1, {len(PARTS)}, 6), got {tr.shape}")
    if n_updates is None:
        finite = np.isfinite(tr[:, 0, 0])
        n_updates = int(np.nonzero(finite)[0][-1]) if finite.any() else 0
    n = min(int(n_updates), tr.shape[0] - 1)
    bodies = tr[: n + 1]
    score = np.array([shown_score(float(x)) for x in bodies[:, _TORSO, 0]])
    if distance is not None and status in ("finished", "fallen"):
        score[-1] = distance
    # The camera stops following at a fall, also a fall that finishes (after the jump
    # rule; its score is short of the line, a landing's is past it).
    fell = status == "fallen" or (status == "finished" and score[-1] < TRACK_LENGTH_M)
    camera = np.empty(n + 1)
    camera[0] = _SPAWN_CAMERA_X
    for k in range(1, n + 1):
        x, y = bodies[k, _TORSO, 0], bodies[k, _TORSO, 1]
        follows = math.isfinite(x) and not (y < -5.0) and not (k == n and fell)
        camera[k] = (
            min(max((x - 14.0) * 20.0, _CAMERA_RANGE[0]), _CAMERA_RANGE[1])
            if follows
            else camera[k - 1]
        )
    held = np.zeros(n + 1, dtype=np.uint8)
    if masks is not None:
        m = np.asarray(masks, dtype=np.uint8)[:n]
        held[1 : m.size + 1] = m
    return Film(bodies, score, camera, held, None, status, label)
