"""Exact play on the ``/qwop-layout`` test page: its own loop under a paused browser
clock, the game started before any update, every key change between two updates."""

from __future__ import annotations

import itertools
import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from tests.browser.conftest import open_paused_page, run_totter

pytestmark = pytest.mark.browser

DATA = Path(__file__).resolve().parents[1] / "data"
#: The test page "loads" its assets for this long (real time).
LOAD_MS = 200


def needs_browser():
    from totter.browser.interface import missing_requirement

    if (reason := missing_requirement()) is not None:
        pytest.skip(reason)


def layout_session(server):
    """The test page's most recently used session (its server side)."""
    (*_, session) = server.app.state.layout_sessions
    return session


@pytest.fixture(scope="module")
def exact_player(server):
    needs_browser()
    from totter.browser.interface import BrowserPlayer, PageProfile

    profile = PageProfile.qwop(f"{server.url}/qwop-layout?load={LOAD_MS}")
    with BrowserPlayer(profile, exact=True) as p:
        yield p


def test_the_pages_loop_runs_each_update_where_the_rule_says(exact_player, server):
    """The page's own loop (its script) against :class:`UpdateTimes`, frame by frame."""
    from totter.browser.clock import UpdateTimes

    url = f"{server.url}/qwop-layout?load=0"
    context, page = open_paused_page(exact_player._browser_or_open(), url)
    try:
        start = float(page.evaluate("performance.now()"))
        frames = UpdateTimes(start).frames()
        now = start
        # Frames until the game is loaded: the runner appears at the next frame, after
        # its updates, and the page takes in the click at that frame's end (before any
        # update of the runner's: none before the first click).
        for t, _ in frames:
            page.clock.run_for(t - now)
            now = t
            ready = "document.body.dataset.loaded === '1' && !!document.querySelector('canvas')"
            if page.evaluate(ready):
                break
        page.locator("#gameContent canvas").first.click()
        seen, want = [], []
        total = 0
        for t, n in itertools.islice(frames, 120):
            page.clock.run_for(t - now)
            now = t
            total += n
            want.append(total)
            seen.append(int(page.evaluate("document.body.dataset.updates")))
        assert seen == want and total >= 55  # 120 frames of 16 ms: 57 or 58 updates
        assert page.evaluate("document.body.dataset.pre") == "0"
    finally:
        context.close()


def test_an_evolved_gait_plays_exactly(exact_player, server):
    from totter.browser.exact import engine_prediction
    from totter.experiments.config import TrialConfig
    from totter.experiments.trial import run_trial
    from totter.gaits import get_representation

    cfg = TrialConfig(
        representation="bitmask",
        init="random",
        population=6,
        evaluations=60,
        time_limit_seconds=8.0,
        seed=3,
    )
    best = run_trial(cfg).best_genome
    rep = get_representation("bitmask")
    schedule = rep.decode(rep.from_json(json.loads(best)))
    run = exact_player.play(schedule, 240)
    want = engine_prediction(schedule.unrolled(240), 240)
    assert run.mode == "exact" and run.pre_click_updates == 0, run
    assert (run.status, run.distance, run.updates) == (want.status, want.distance, want.updates)
    session = layout_session(server)
    assert session.pre_click_updates == 0
    expected = want.updates if want.status != "timeout" else 240
    assert session.game.updates >= expected  # the page played at least to the end


def test_a_loop_that_starts_after_loading_is_found_and_played_exactly(exact_player, server):
    """A page whose loop reads its clock first only after loading (at a frame that
    depends on real load time): the start is narrowed down from the canvas."""
    from totter.browser.exact import engine_prediction
    from totter.gaits.files import load_gait

    saved = exact_player.profile
    exact_player.profile = replace(saved, url=f"{server.url}/qwop-layout?load={LOAD_MS}&loop=late")
    try:
        masks = load_gait(DATA / "finishing-run.json").schedule.unrolled(360)
        run = exact_player.play(masks, 360)
    finally:
        exact_player.profile = saved
    want = engine_prediction(masks, 360)
    assert (run.status, run.distance, run.updates) == (want.status, want.distance, 360), run
    session = layout_session(server)
    assert session.pre_click_updates == 0
    assert session.applied[:360] == [int(m) for m in masks]  # every update got its keys


def test_a_falling_gait_reads_its_fall(exact_player, server):
    run = exact_player.play([2], 300)  # hold O: falls at update 48, at 0.6 m
    assert (run.status, run.distance, run.updates) == ("fallen", 0.6, 48), run
    session = layout_session(server)
    assert session.end is not None and session.end.updates == 48


def test_a_fall_saved_as_a_shot_and_a_video(exact_player, tmp_path):
    shot, video = tmp_path / "end.png", tmp_path / "run.gif"
    run = exact_player.play([2], 300, shot=shot, video=video, video_stride=4)
    assert (run.status, run.updates) == ("fallen", 48), run
    with Image.open(video) as gif:
        frames = gif.n_frames
        assert gif.size == (640, 400)
    assert frames == 48 // 4  # one frame every 4th update, to the fall
    with Image.open(shot) as png:
        assert png.size == (640, 400)
    with pytest.raises(ValueError, match="video_stride"):
        exact_player.play([2], 300, video=video, video_stride=0)


def test_a_late_click_is_another_game(exact_player, server):
    """Updates between the runner's appearance and the click only add head torque, and
    the same keys then make another run: what a person's game adds."""
    from totter.game import Game

    url = f"{server.url}/qwop-layout?load=0"
    context, page = open_paused_page(exact_player._browser_or_open(), url)
    try:
        page.clock.run_for(400)  # the canvas comes at 200 ms, the runner soon after; updates pass
        page.locator("#gameContent canvas").first.click()
        page.keyboard.down("q")
        page.clock.run_for(1000)
        page.keyboard.up("q")
        session = layout_session(server)
        late = session.pre_click_updates
        assert late >= 4 and session.game.pre_click_updates == late
        masks = session.applied
        assert masks and set(masks) == {8}
        replay, clicked_at_once = Game(pre_click_updates=late), Game()
        for m in masks:
            replay.step(m)
            clicked_at_once.step(m)
        np.testing.assert_array_equal(replay.bodies, session.game.bodies)
        assert not np.array_equal(clicked_at_once.bodies, session.game.bodies)
    finally:
        context.close()


def test_a_page_that_never_starts_is_one_error(exact_player, server):
    from totter.browser.interface import PageProfile

    # The watch page has a canvas but no game loop to start.
    saved = exact_player.profile, exact_player.start_timeout
    exact_player.profile = replace(PageProfile.qwop(f"{server.url}/watch"), canvas="canvas")
    exact_player.start_timeout = 2.0
    try:
        run = exact_player.play([8], 60)
    finally:
        exact_player.profile, exact_player.start_timeout = saved
    assert run.status == "error" and "did not start" in run.error, run
    assert run.mode == "exact" and np.isnan(run.distance)


def test_play_in_browser_exact_shows_the_finish_and_saves_the_canvas(server, tmp_path):
    """The finishing run, exactly, through the command: the panel's text is the engine's."""
    needs_browser()
    shot = tmp_path / "end.png"
    args = [
        "play-in-browser", str(DATA / "finishing-run.json"), "--page", "qwop",
        "--url", f"{server.url}/qwop-layout?load={LOAD_MS}", "--exact", "--shot", str(shot),
        "--json",
    ]  # fmt: skip
    res = run_totter(*args, timeout=600)
    assert res.returncode == 0, res.stderr
    out = json.loads(res.stdout.strip().splitlines()[-1])
    sim = out["simulated"]
    assert out["mode"] == "exact" and out["exact"] is True, out
    assert (out["status"], out["distance"], out["shown_seconds"]) == ("finished", 100.0, 5.3)
    assert (sim["status"], sim["distance"], sim["updates"]) == ("finished", 100.0, 1587)
    assert out["updates"] == 1587 and out["pre_click_updates"] == 0
    # How fast it plays is measured by benchmarks/browser.py, not here (the machine may
    # be loaded); the wall time is reported.
    assert out["wall_seconds"] > 0 and out["page_ms"] > 1587 * 1000 / 30 - 1  # 52.9 s of clock
    session = layout_session(server)
    assert (session.pre_click_updates, session.end.updates) == (0, 1587)
    from totter.browser.detect import QWOP_PANEL_RGB, ColourSignature

    panel = ColourSignature(QWOP_PANEL_RGB, 40, 0.16)
    assert panel.matches(Image.open(shot))


def test_a_run_that_brakes_at_a_check_plays_exactly(exact_player, server):
    """The page draws each update with the camera of the update before: a run whose camera
    slows from 8 px an update to 3 at the check after update 60 (the first 150 updates of
    the PPO baseline's run) was called a lost step on the real page, and is exact here."""
    from totter.browser.exact import engine_prediction
    from totter.gaits.files import load_gait

    masks = load_gait(DATA / "braking-run.json").schedule.unrolled(150)
    want = engine_prediction(masks, 150)
    moves = np.diff(want.camera_px)
    assert moves[59] > 7.5 and moves[60] < 3.5  # it brakes over update 61
    run = exact_player.play(masks, 150)
    assert run.mode == "exact" and run.error is None, run
    assert (run.status, run.distance, run.updates) == (want.status, want.distance, want.updates)
