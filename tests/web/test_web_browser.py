"""End to end in headless Chromium: the play page, its keys, game over, tabs, and replays."""

from __future__ import annotations

import base64
import io
import json
import time

import numpy as np
import pytest
from PIL import Image

from totter.game import Game, rollout
from totter.render import draw_film, look, play_film
from totter.render.draw import stamp_boxes
from totter.web.replay import load_gait_file

pytestmark = pytest.mark.browser

PANEL = np.array([28, 52, 104])  # static/draw.js PANEL_RGB
SKIN = np.array(look.rgb(look.KIT["skin"]))
HAIR = np.array(look.rgb(look.KIT["hair"]))
FELL = np.array(look.rgb(look.COLOURS["stamp_fell"]))


def canvas_image(page) -> np.ndarray:
    png = page.locator("#game").screenshot()
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)


def share(img: np.ndarray, colour: np.ndarray, tol: int = 12) -> float:
    return float(np.all(np.abs(img - colour) <= tol, axis=2).mean())


def open_play(page, server):
    page.goto(server.url + "/play")
    page.wait_for_function("document.body.dataset.drawn !== undefined")
    sid = page.evaluate("document.body.dataset.session")
    return server.app.state.sessions[sid]


def test_play_page_loads_and_draws_the_runner(page, server):
    session = open_play(page, server)
    img = canvas_image(page)
    assert abs(img.shape[0] - 400) <= 1 and abs(img.shape[1] - 640) <= 1
    assert img.std() > 20, "the canvas is blank"
    assert len(np.unique(img.reshape(-1, 3), axis=0)) > 50
    # The runner: skin and hair pixels where the spawn pose puts them.
    assert share(img, SKIN) > 0.01 and share(img, HAIR) > 0.0005
    g = Game()
    torso_x = g.bodies[0, 0] * 20 - g.camera_x
    cols = np.where(np.all(np.abs(img - SKIN) <= 12, axis=2))[1]
    assert abs(np.median(cols) - torso_x) < 120
    assert session.game.updates == 0 and not session.started  # waits for the click
    assert share(img, PANEL) < 0.01
    assert page.js_errors == []


def test_keys_move_the_runner_on_the_server(page, server, snapshot):
    session = open_play(page, server)
    before = canvas_image(page)
    page.click("#game")
    page.keyboard.down("q")
    time.sleep(0.5)
    page.keyboard.up("q")
    page.keyboard.down("p")
    time.sleep(0.5)
    page.keyboard.up("p")
    time.sleep(0.2)
    applied = list(session.applied)
    assert session.started and len(applied) >= 25
    # The server applied exactly the keys pressed, in order: Q, then P, then none.
    runs = [m for i, m in enumerate(applied) if i == 0 or applied[i - 1] != m]
    assert [m for m in runs if m] == [8, 1] and runs[-1] == 0
    assert applied.count(8) >= 10 and applied.count(1) >= 10
    # Its state is exactly our engine run with those keys, and the runner moved.
    masks, bodies = snapshot(session)
    r = rollout([masks], len(masks), loop=False, trace=True)
    assert np.array_equal(r.trace[0, -1], bodies)
    assert not np.allclose(session.game.bodies[:, :3], Game().bodies[:, :3], atol=1e-3)
    page.wait_for_function(f"Number(document.body.dataset.drawn) >= {len(applied)}")
    after = canvas_image(page)
    assert np.abs(after - before).mean() > 1
    # R restarts from the spawn pose.
    page.keyboard.press("r")
    page.wait_for_function("window.totter.frame.resets === 1")
    assert session.resets == 1


def test_holding_o_shows_the_game_over_panel(page, server):
    session = open_play(page, server)
    page.click("#game")
    page.keyboard.down("o")
    page.wait_for_function("document.body.dataset.status === 'fallen'", timeout=10_000)
    page.keyboard.up("o")
    (event,) = session.events
    assert event.kind == "fallen" and 40 <= event.updates <= 90  # O alone falls at ~48
    # Exactly our engine's fall for the masks the server applied (none, then O).
    masks = np.array(session.applied[: event.updates], np.uint8)
    assert set(np.unique(masks)) <= {0, 2} and masks[-1] == 2
    r = rollout([masks], event.updates, loop=False)
    assert r.status[0] == "fallen" and r.updates[0] == event.updates
    assert r.distance[0] == event.distance
    page.wait_for_timeout(100)
    img = canvas_image(page)
    assert share(img, PANEL, tol=20) > 0.3
    text = page.locator("#status").inner_text()
    assert text == f"You fell: {event.distance:.1f} metres"


def test_many_tabs_play_independently(browser, server):
    ctx = browser.new_context()
    try:
        pages = [ctx.new_page() for _ in range(6)]
        for pg in pages:
            pg.goto(server.url + "/play")
        sessions = []
        for pg in pages:
            pg.wait_for_function("document.body.dataset.drawn !== undefined")
            sessions.append(server.app.state.sessions[pg.evaluate("document.body.dataset.session")])
        assert len({s.id for s in sessions}) == 6
        pages[0].click("#game")
        pages[0].keyboard.down("q")
        pages[1].click("#game")
        pages[1].keyboard.down("o")
        time.sleep(0.6)
        pages[0].keyboard.up("q")
        pages[1].keyboard.up("o")
        assert 8 in sessions[0].applied and 2 not in sessions[0].applied
        assert 2 in sessions[1].applied and 8 not in sessions[1].applied
        assert all(s.game.updates == 0 for s in sessions[2:])
        for pg in pages:
            pg.close()
    finally:
        ctx.close()


def totter_replay(path) -> dict | None:
    """The outcome ``totter replay GAIT --json`` prints (None without the CLI)."""
    try:
        from typer.testing import CliRunner

        from totter.cli import app
    except ImportError:
        return None
    res = CliRunner().invoke(app, ["replay", str(path), "--json"])
    assert res.exit_code == 0, res.output
    return json.loads(res.output.strip().splitlines()[-1])


def test_replay_shows_the_rollout_outcome(page, server, gait_dir):
    for name in ("fall_o.json", "shuffle.json"):
        gait = load_gait_file(gait_dir / name)
        r = rollout([gait.unrolled(1350)], 1350, loop=False)
        cli = totter_replay(gait_dir / name)
        if cli is not None:  # the same as `totter replay`
            assert (cli["status"], cli["updates"], cli["distance"]) == (
                r.status[0],
                r.updates[0],
                r.distance[0],
            )
        page.goto(f"{server.url}/watch?id=file:{name}")
        page.wait_for_function("document.body.dataset.loaded === 'true'")
        out = page.locator("#outcome")
        assert out.get_attribute("data-status") == r.status[0]
        assert int(out.get_attribute("data-updates")) == r.updates[0]
        assert float(out.get_attribute("data-distance")) == r.distance[0]
        assert page.locator("#o-status").inner_text() == r.status[0]
        # Step, scrub and play move through the frames.
        page.click("#fwd")
        assert page.evaluate("document.body.dataset.frame") == "1"
        page.click("#last")
        assert int(page.evaluate("document.body.dataset.frame")) == r.updates[0]
        img = canvas_image(page)
        if r.status[0] == "fallen":  # stamped as in the videos, not the play page's panel
            assert share(img, FELL, tol=20) > 0.005 and share(img, PANEL, tol=20) < 0.01
        page.click("#first")
        page.select_option("#speed", "8")
        page.click("#play")
        page.wait_for_function("Number(document.body.dataset.frame) > 20")
        page.click("#play")
        assert page.evaluate("document.body.dataset.playing") == "false"
        page.fill("#scrub", "10")
        assert page.evaluate("document.body.dataset.frame") == "10"
    assert page.js_errors == []


def test_index_lists_the_gaits(page, server):
    page.goto(server.url + "/")
    page.wait_for_function("document.body.dataset.loaded === 'true'")
    links = page.locator("a.gait-link")
    names = sorted(links.all_inner_texts())
    assert names == ["broken.json", "fall_o.json", "shuffle.json"]
    with page.expect_navigation():
        page.locator("a.gait-link", has_text="fall_o.json").click()
    # document.body is null for a moment while the new page loads.
    page.wait_for_function("document.body && document.body.dataset.loaded === 'true'")
    assert page.locator("#o-status").inner_text() == "fallen"


def test_watch_opens_a_gait_file_from_disk(page, server, gait_dir):
    page.goto(server.url + "/watch")
    page.set_input_files("#file", str(gait_dir / "shuffle.json"))
    page.wait_for_function("document.body.dataset.loaded === 'true'")
    assert page.locator("#name").inner_text() == "shuffle.json"


def test_watch_draws_what_the_pictures_draw(page, server):
    # The page and the pictures follow one set of drawing rules: the watch page's canvas
    # and totter.render's picture of the same update agree nearly pixel for pixel (text
    # and edge smoothing aside), here the finish of a run and a moment mid-race.
    from pathlib import Path

    from totter.gaits import load_gait
    from totter.gaits.files import replay_updates

    path = Path(__file__).parents[1] / "data" / "finishing-run.json"
    g = load_gait(path)
    n = replay_updates(g.schedule, g.extra)
    film = play_film(g.schedule.unrolled(n), n, pre_click_updates=g.pre_click_updates)
    page.goto(server.url + "/watch")
    page.set_input_files("#file", str(path))
    page.wait_for_function("document.body.dataset.loaded === 'true'")
    for k in (700, film.updates):
        page.evaluate(f"window.totter.show({k})")
        url = page.evaluate("document.getElementById('game').toDataURL('image/png')")
        png = base64.b64decode(url.split(",", 1)[1])
        web = np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)
        ours = np.asarray(draw_film(film, k).convert("RGB")).astype(int)
        assert web.shape == ours.shape
        if k == film.updates:  # the finish is stamped where the pictures stamp it
            ((x0, y0, x1, y1),) = stamp_boxes([("FINISHED 52.90 s", "finished")], 640)
            inside = web[round(y0) + 3 : round(y1) - 3, round(x0) + 3 : round(x1) - 3]
            assert share(inside, np.array(look.rgb(look.COLOURS["stamp"]))) > 0.4
        # Compared in 8 x 8 blocks: the canvas smooths edges, Pillow does not.
        web, ours = (a.reshape(50, 8, 80, 8, 3).mean(axis=(1, 3)) for a in (web, ours))
        close = np.all(np.abs(web - ours) <= 20, axis=2).mean()
        assert close > 0.95, (k, close)
    assert page.js_errors == []
