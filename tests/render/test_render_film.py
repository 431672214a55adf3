"""A film is the game as it was shown: the engine's states, its score, camera and keys."""

from __future__ import annotations

import numpy as np
import pytest

from totter.gaits import load_gait
from totter.gaits.files import replay_updates
from totter.game import PARTS, Game, rollout
from totter.render import draw_film, film_from_trace, look, play_film

TORSO = PARTS.index("torso")


@pytest.mark.parametrize("name", ["finishing-run", "best-run"])
def test_a_film_is_the_rollout(name, films, runs):
    g = load_gait(runs[name])
    n = replay_updates(g.schedule, g.extra)
    masks = g.masks_for(n)
    r = rollout([masks], n, loop=g.loop, trace=True, pre_click_updates=g.pre_click_updates)
    film = films[name]
    assert (film.status, film.updates) == (r.status[0], r.updates[0]) == ("finished", film.updates)
    assert film.score[-1] == r.distance[0]
    assert film.seconds(film.updates) == pytest.approx(r.game_seconds[0], abs=1e-9)
    assert np.array_equal(film.bodies, r.trace[0, : film.updates + 1])
    assert np.array_equal(film.masks[1:], masks[: film.updates]) and film.masks[0] == 0
    # A bare trace gives the same score and camera, by the game's rules.
    bare = film_from_trace(r.trace[0], film.updates, status="finished", distance=r.distance[0])
    assert np.array_equal(bare.score, film.score)
    assert np.array_equal(bare.camera_x, film.camera_x)


def test_the_hud_shows_the_games_score_and_clock(films, runs, monkeypatch):
    # The record run falls after the jump rule: its score (97.8 m, where it fell) is not
    # torso x / 10, which the pictures used to print.
    film = films["best-run"]
    g = load_gait(runs["best-run"])
    game = Game(pre_click_updates=g.pre_click_updates)
    shown: list[tuple[str, str]] = []
    monkeypatch.setattr(look, "score_text", lambda d: shown.append(("score", d)) or f"{d}")
    monkeypatch.setattr(look, "clock_text", lambda t: shown.append(("clock", t)) or f"{t}")
    keys = g.masks_for(film.updates)
    for k in range(film.updates + 1):
        if k in (0, 1, 600, film.updates - 1, film.updates):
            shown.clear()
            draw_film(film, k, width=64, height=40)
            assert [what for what, _ in shown] == ["score", "clock"]
            assert shown[0][1] == game.distance, k
            assert shown[1][1] == pytest.approx(game.game_seconds, abs=1e-9), k
        if k < film.updates:
            game.step(int(keys[k]))
    assert game.finished and game.distance == 97.8
    assert round(film.bodies[-1, TORSO, 0] / 10, 1) != 97.8


def test_a_film_stops_at_the_limit_as_a_timeout():
    masks = np.zeros(90, np.uint8)  # no keys: the runner stands
    film = play_film(masks, 90)
    assert (film.status, film.updates) == ("timeout", 90)
    assert not film.ended_by(90) and film.seconds(200) == 3.0
    with pytest.raises(ValueError, match="one mask per update"):
        play_film(masks[:10], 90)
