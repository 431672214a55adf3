"""The paper's interface against our own page in headless Chromium."""

from __future__ import annotations

import math

import pytest

pytestmark = pytest.mark.browser


def last_session(server):
    state = server.app.state
    sessions = [*state.closed_sessions, *state.sessions.values()]
    return max(
        (s for s in sessions if s.started), key=lambda s: s.events[0].monotonic if s.events else 0
    )


def test_fall_detected_by_colour_within_half_a_second_and_read_by_ocr(player, server):
    run = player.play([2], max_updates=300)  # holding only O falls at update ~48
    session = last_session(server)
    (event,) = session.events
    assert event.kind == "fallen" and 40 <= event.updates <= 90  # ~48 after O goes down
    assert run.status == "fallen", run
    assert run.detected_at is not None
    lag = run.detected_at - event.monotonic
    assert 0.0 <= lag <= 0.5, f"detected {lag:.3f} s after the server's fall"
    assert abs(run.distance - event.distance) <= 0.1 + 1e-9, (run.ocr_text, event)
    assert abs(run.game_seconds - event.game_seconds) <= 0.1 + 1e-9
    assert run.updates == round(run.game_seconds * 30)
    assert run.key_events == 1 and run.samples >= 4


def test_time_out_reads_the_running_distance(player, server):
    run = player.play([1], max_updates=45)  # P alone does not fall
    assert run.status == "timeout", run
    assert run.updates == 45 and run.game_seconds == 1.5
    assert math.isfinite(run.distance) and -3.5 < run.distance < 3


def test_finish_panel_is_read_as_a_finish(player):
    """A finish is rare in a short test, so draw one with the page's own renderer."""
    from totter.game import Game

    box = player.load()
    bodies = Game().bodies[:, :3].copy()
    bodies[:, 0] += 1000
    state = {
        "b": bodies.tolist(),
        "h": [[500, 8.775, 0], [500.865, 5.0575, 0]],
        "cam": (bodies[0, 0] - 14) * 20,
        "d": 100.2,
        "t": 61.3,
        "s": "finished",
        "started": True,
        "end": {"d": 100.2, "t": 61.3},
    }
    player.page.evaluate(
        "st => TotterDraw.drawScene(document.getElementById('game').getContext('2d'),"
        " window.totter.world, st)",
        state,
    )
    img = player.sample(box)
    assert player.profile.game_over.matches(player.sample_small(box))
    run = player._result(box, img, 0.0, 1.0, 1.0, 0, 1)
    assert (run.status, run.distance, run.game_seconds, run.updates) == (
        "finished",
        100.2,
        61.3,
        1839,
    )


def test_ocr_reads_our_page_exactly(player):
    """Distances and times from -3.4 m to past the finish, drawn by the page, read back."""
    import random

    from totter.browser.ocr import read_result
    from totter.browser.page import crop
    from totter.game import Game

    rng = random.Random(7)
    box = player.load()
    spawn = Game().bodies[:, :3]
    for _ in range(10):
        d = round(rng.uniform(-3.4, 110.4), 1)
        t = round(rng.uniform(0.5, 150.0), 1)
        status = rng.choice(["fallen", "finished"])
        bodies = spawn.copy()
        bodies[:, 0] += max(d, 0.0) * 10
        state = {
            "b": bodies.tolist(),
            "h": [[500, 8.775, 0], [500.865, 5.0575, 0]],
            "cam": (bodies[0, 0] - 14) * 20,
            "d": d,
            "t": t,
            "s": status,
            "started": True,
            "end": {"d": d, "t": t},
        }
        player.page.evaluate(
            "st => TotterDraw.drawScene(document.getElementById('game').getContext('2d'),"
            " window.totter.world, st)",
            state,
        )
        img = player.sample(box)
        panel = read_result(crop(img, player.profile.result_box))
        hud = read_result(crop(img, player.profile.hud_box))
        assert panel.distance == d and hud.distance == d, (d, panel.text, hud.text)
        assert hud.seconds == t, (t, hud.text)
        if status == "finished":
            assert panel.seconds == t, (t, panel.text)
