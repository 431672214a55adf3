"""The end of the race on a whole finishing run, update by update.

``tests/data/finishing-run.json`` is a run found by ``totter sprint`` that finishes 100 m
on the engine. Stepping it checks the order of the game's end-of-race rules
(``engine/NOTES.md``): the score follows the torso until the jump rule fires (the left
foot touching the track past 98.9 m), the landing comes after it (the left foot past
100 m), and at the landing the score and the timer freeze, the game ends and the world
pauses.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from totter.gaits import load_gait
from totter.game import PARTS, Game, rollout

RUN = Path(__file__).parent / "data" / "finishing-run.json"
TORSO, LEFT_FOOT = PARTS.index("torso"), PARTS.index("leftFoot")
#: Half the diagonal of the left foot's box (1.35 x 0.675): how far a contact point on it
#: can be from its centre.
FOOT_REACH = math.hypot(1.35, 0.675)


def _js_round(x: float) -> float:
    return math.floor(x + 0.5)


def test_the_rules_fire_in_order_along_a_finishing_run():
    gait = load_gait(RUN)
    assert not gait.loop
    masks = gait.schedule.masks
    game = Game()
    jumped_at = finished_at = None
    for k, mask in enumerate(masks, start=1):
        was_jumped = game.jumped
        game.step(int(mask))
        assert game.updates == k
        if game.jumped and not was_jumped:
            jumped_at = k
            # The jump rule: a left-foot contact past 98.9 m (x = 989) fired it.
            assert game.bodies[LEFT_FOOT, 0] > 989.0 - FOOT_REACH
        if game.finished:
            finished_at = k
            break
        assert not game.ended and not game.fallen
        # Until the landing the score is the torso's rounded x, in metres.
        assert game.distance == _js_round(game.bodies[TORSO, 0]) / 10
        assert math.isclose(game.game_seconds, k / 30, abs_tol=1e-9)
    assert jumped_at is not None and finished_at is not None, (jumped_at, finished_at)
    assert jumped_at <= finished_at == len(masks)
    # The landing: the left foot past 100 m, the score at least 100, the game over.
    assert game.bodies[LEFT_FOOT, 0] > 1000.0 - FOOT_REACH
    assert game.distance >= 100.0 and game.ended and game.status == "finished"
    frozen = (game.bodies.copy(), game.distance, game.game_seconds, game.updates)
    # After it the world is paused: further updates change nothing.
    for mask in (8, 4, 2, 1, 15, 0):
        game.step(mask, 10)
    np.testing.assert_array_equal(game.bodies, frozen[0])
    assert (game.distance, game.game_seconds, game.updates) == frozen[1:]
    # The batch engine agrees: the same finish update and score.
    r = rollout(masks[None, :], len(masks) + 30, loop=False)
    assert r.status[0] == "finished" and r.updates[0] == finished_at
    assert r.distance[0] == frozen[1]
    assert gait.extra["finished"] is True
    assert math.isclose(gait.extra["finish_seconds"], finished_at / 30)
