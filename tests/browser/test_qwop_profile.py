"""The ``qwop`` profile (the real QWOP page's layout) against our page drawn that way."""

from __future__ import annotations

import json
import math
import random
from dataclasses import replace

import numpy as np
import pytest
from tests.browser.conftest import run_totter

pytestmark = pytest.mark.browser

#: The test page "loads" for 2.5 s, or as long as ?load= says: quicker tests load it for
#: 0.4 s and wait 0.8 s (the CLI test keeps the page's and the profile's own times).
TEST_LOAD_MS = 400
TEST_SETTLE = 0.8


def last_session(server):
    """The test page's most recently used session that has started."""
    (*_, session) = (s for s in server.app.state.layout_sessions if s.started)
    return session


@pytest.fixture(scope="module")
def qwop_player(server):
    from totter.browser.interface import BrowserPlayer, PageProfile, missing_requirement

    reason = missing_requirement()
    if reason is not None:
        pytest.skip(reason)
    profile = PageProfile.qwop(f"{server.url}/qwop-layout?load={TEST_LOAD_MS}")
    with BrowserPlayer(replace(profile, settle_seconds=TEST_SETTLE)) as p:
        yield p


def draw(player, **fields):
    """Draw the page's current frame with some fields changed, in the page's layout."""
    player.page.evaluate("f => window.qwopLayout.pin(f)", fields)


def test_profile_is_the_measured_layout():
    from totter.browser.interface import PageProfile

    p = PageProfile.qwop("https://example.invalid/qwop")
    assert p.url == "https://example.invalid/qwop" and p.canvas == "#gameContent canvas"
    assert p.click == (0.5, 0.5) and p.ready is None and p.settle_seconds >= 3.0
    assert p.game_over.colour == (237, 237, 237) and p.game_over.tolerance == 40
    assert p.game_over.min_fraction == 0.16
    assert p.result_box == (0.325, 0.46, 0.666, 0.5475)
    assert p.hud_box == (0.36, 0.05, 0.63, 0.13)


def test_fall_is_detected_and_the_panel_read(qwop_player, server):
    run = qwop_player.play([2], max_updates=300)  # hold O: falls at update ~48
    (event,) = last_session(server).events
    assert event.kind == "fallen" and run.status == "fallen", run
    assert 0.0 <= run.detected_at - event.monotonic <= 0.5
    # The panel shows the distance at the fall; the running display may have moved on.
    assert abs(run.distance - event.distance) <= 0.1 + 1e-9, (run.ocr_text, event)
    assert abs(run.game_seconds - event.game_seconds) <= 0.25


def test_time_out_reads_the_running_distance(qwop_player, server):
    run = qwop_player.play([1], max_updates=45)  # P alone stands
    assert run.status == "timeout", run
    assert (run.updates, run.game_seconds) == (45, 1.5)
    session = last_session(server)
    assert session.events == [] and abs(run.distance - session.game.distance) <= 0.3


def test_game_over_colour_covers_the_panel_not_play(qwop_player):
    box = qwop_player.load()
    sig = qwop_player.profile.game_over
    qwop_player.page.mouse.click(box["x"] + box["width"] / 2, box["y"] + box["height"] / 2)
    qwop_player.page.keyboard.down("o")  # falls after about 1.6 s
    during_play = sig.fraction(qwop_player.sample_small(box))
    qwop_player.page.wait_for_function("document.body.dataset.status === 'fallen'", timeout=5000)
    qwop_player.page.keyboard.up("o")
    qwop_player.page.wait_for_timeout(100)  # the next animation frame draws the panel
    at_game_over = sig.fraction(qwop_player.sample_small(box))
    assert 0.01 < during_play < 0.08 and 0.2 < at_game_over < 0.3, (during_play, at_game_over)


def test_panel_and_running_distance_are_read_exactly(qwop_player):
    """Falls and finishes the page draws, from -3.4 m to past the finish, read back."""
    from totter.browser.page import read_hud, read_panel

    prof = qwop_player.profile
    box = qwop_player.load()
    rng = random.Random(11)
    try:
        for status in ["fallen", "finished"] * 3:
            d, live = round(rng.uniform(-3.4, 110.4), 1), round(rng.uniform(-3.4, 110.4), 1)
            t = round(rng.uniform(0.5, 150.0), 1)
            draw(qwop_player, s=status, d=live, t=t + 1, end={"d": d, "t": t})
            img = qwop_player.sample(box)
            read_status, panel = read_panel(prof, img)
            hud = read_hud(prof, img)
            assert read_status == status, (status, panel.text)
            assert panel.distance == d and hud.distance == live, (d, live, panel.text, hud.text)
            # The finish panel shows the timer rounded to a whole second, over ten.
            shown = math.floor(t + 0.5) / 10 if status == "finished" else None
            assert panel.seconds == shown, (t, panel.text)
        # The real page's bar is narrower than a long result, which stands out of it
        # (a finish at 100.1 m after 106.3 s was once read as 0.1 m): read whole.
        draw(qwop_player, s="finished", d=99.4, t=107.0, end={"d": 100.1, "t": 106.3})
        img = qwop_player.sample(box)
        grey = np.asarray(img.convert("L"))
        rows = slice(round(0.5425 * img.height) + 2, round(0.6275 * img.height) - 2)
        bar = np.flatnonzero((grey[rows] < 96).all(axis=0))
        bar = bar[(bar > 0.2 * img.width) & (bar < 0.8 * img.width)]
        white = np.flatnonzero((grey[rows] >= 250).any(axis=0))
        assert white[0] < bar[0] and white[-1] > bar[-1], (white[[0, -1]], bar[[0, -1]])
        read_status, panel = read_panel(prof, img, agreed=True)
        assert (read_status, panel.distance, panel.seconds) == ("finished", 100.1, 10.6), panel
        # A whole play's result from that panel: the shown time, back in game seconds.
        draw(qwop_player, s="finished", d=100.9, end={"d": 100.3, "t": 58.7})
        assert prof.game_over.matches(qwop_player.sample_small(box))
        run = qwop_player._result(box, qwop_player.sample(box), 0.0, 1.0, 1.0, 0, 1)
        assert (run.status, run.distance, run.game_seconds, run.updates) == (
            "finished",
            100.3,
            59.0,
            1770,
        )
    finally:
        qwop_player.page.evaluate("window.qwopLayout.pin(null)")


def test_play_in_browser_with_the_qwop_profile_and_no_other_flag(server, tmp_path):
    """The kept-aside check, on our page: `--page qwop --url URL --json` and nothing else."""
    from totter.browser.interface import missing_requirement
    from totter.gaits import save_gait

    if (reason := missing_requirement()) is not None:
        pytest.skip(reason)
    gait = save_gait(tmp_path / "o.json", "bitmask", ["N"], max_updates=300)  # N: O held
    args = ["--page", "qwop", "--url", f"{server.url}/qwop-layout", "--json"]
    res = run_totter("play-in-browser", str(gait), *args)
    assert res.returncode == 0, res.stderr
    out = json.loads(res.stdout.strip().splitlines()[-1])
    assert out["status"] == "fallen" and out["simulated"]["status"] == "fallen"
    assert abs(out["distance"] - out["simulated"]["distance"]) <= 0.2 + 1e-9
    # Real-time play: the page's clock may run a few updates late on a loaded machine.
    assert abs(out["updates"] - out["simulated"]["updates"]) <= 12
    assert math.isfinite(out["game_seconds"])


def test_qwop_profile_needs_a_url(tmp_path):
    pytest.importorskip("typer")
    from typer.testing import CliRunner

    from totter.cli.app import app
    from totter.gaits import save_gait

    gait = save_gait(tmp_path / "o.json", "bitmask", ["N"])
    res = CliRunner().invoke(app, ["play-in-browser", str(gait), "--page", "qwop"])
    assert res.exit_code == 2 and "--page qwop needs --url" in res.output
    res = CliRunner().invoke(app, ["play-in-browser", str(gait), "--page", "real"])
    assert res.exit_code == 2 and "unknown --page 'real' (valid: totter, qwop, other)" in res.output
