"""A race: each runner stops at its own finish, stamped there; the first to finish leads."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from totter.render import draw_race, frame_indices, look, race_line, render_race, save_gif
from totter.render.draw import stamp_boxes


@pytest.fixture()
def stamps_drawn(monkeypatch):
    """The stamp lines of every frame drawn while the fixture is used."""
    from totter.render import draw

    seen: list[list[tuple[str, str]]] = []
    real = draw.draw_frame

    def spy(*args, **kwargs):
        seen.append(list(kwargs.get("stamps", ())))
        return real(*args, **kwargs)

    monkeypatch.setattr(draw, "draw_frame", spy)
    return seen


def test_the_first_to_finish_leads_to_the_end(films):
    fast, slow = films["best-run"], films["finishing-run"]
    assert fast.updates == 1268 < slow.updates == 1587
    for a, b in ((fast, slow), (slow, fast)):  # whichever is drawn solid
        for k in range(fast.updates, slow.updates + 40):
            leader, line = race_line(a, b, k)
            assert leader is fast and line == "best-run finished first", k
    # Before any finish, the one the game scores further leads.
    k = 900
    ahead = fast if fast.score[k] > slow.score[k] else slow
    leader, line = race_line(fast, slow, k)
    assert leader is ahead and line.startswith(f"{ahead.label} leads by")


def test_each_runner_stops_at_its_own_finish_marked_finished(films, stamps_drawn):
    fast, slow = films["best-run"], films["finishing-run"]
    draw_race(slow, fast, fast.updates - 1, width=64, height=40)
    assert stamps_drawn[-1] == []
    draw_race(slow, fast, fast.updates, width=64, height=40)
    assert stamps_drawn[-1] == [("best-run FINISHED 42.27 s", "finished")]
    draw_race(slow, fast, slow.updates, width=64, height=40)
    assert stamps_drawn[-1] == [
        ("best-run FINISHED 42.27 s", "finished"),
        ("finishing-run FINISHED 52.90 s", "finished"),
    ]
    # The winner's game is over: it is drawn in its last state, not run on.
    assert fast.at(slow.updates) == fast.updates


def test_a_race_gif_ends_with_both_finished_and_the_card(films, tmp_path):
    fast, slow = films["best-run"], films["finishing-run"]
    card = ["best-run: finished in 42.27 s", "finishing-run: finished in 52.90 s"]
    clip = render_race(fast, slow, card=card, stride=30, width=640, height=400, card_seconds=2.5)
    assert len(clip) == len(frame_indices(slow.updates, 30)) + 1
    path = save_gif(clip, tmp_path / "race.gif")
    with Image.open(path) as gif:
        assert gif.n_frames == len(clip)
        gif.seek(gif.n_frames - 1)
        assert gif.info["duration"] == 2500
        last = np.asarray(gif.convert("RGB")).astype(int)
    lines = [
        ("best-run FINISHED 42.27 s", "finished"),
        ("finishing-run FINISHED 52.90 s", "finished"),
    ]
    gold = np.array(look.rgb(look.COLOURS["stamp"]))
    for x0, y0, x1, y1 in stamp_boxes(lines, 640):  # both stamps, above the card
        region = last[round(y0) + 3 : round(y1) - 3, round(x0) + 3 : round(x1) - 3]
        assert np.all(np.abs(region - gold) <= 8, axis=2).mean() > 0.4
