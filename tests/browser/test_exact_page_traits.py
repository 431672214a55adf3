"""Exact play against what the real QWOP page does, copied by the ``/qwop-layout`` test
page (docs/browser.md): a canvas that comes only once the page's clock runs, a click whose
change shows a frame before the first world step or with it, a
camera that first moves at the second update, and intro and help panels as light as a
game-over panel. Each test here failed on the player before it knew of them."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

pytestmark = pytest.mark.browser

DATA = Path(__file__).resolve().parents[1] / "data"


@pytest.fixture(scope="module")
def play(server):
    """``play(query, masks, limit)``: one exact play on the test page with ``query``."""
    from totter.browser.interface import BrowserPlayer, PageProfile, missing_requirement

    if (reason := missing_requirement()) is not None:
        pytest.skip(reason)
    with BrowserPlayer(PageProfile.qwop(server.url), exact=True, start_timeout=20) as player:

        def run(query: str, masks, limit: int):
            player.profile = player.profile.with_url(f"{server.url}/qwop-layout?{query}")
            return player.play(masks, limit)

        yield run


def finishing(limit: int):
    from totter.gaits.files import load_gait

    return load_gait(DATA / "finishing-run.json").schedule.unrolled(limit)


def test_a_late_canvas_is_waited_for_on_a_running_clock(play):
    run = play("load=200&canvas=300", [2] * 300, 300)  # hold O: falls at update 48, 0.6 m
    assert (run.status, run.distance, run.updates) == ("fallen", 0.6, 48), run


@pytest.mark.parametrize("click", ["now", "late"])
def test_every_update_gets_its_keys_whichever_frame_takes_the_click(play, server, click):
    """The click's change shows with the first world step or a frame before it (a click
    taken in at once), or two frames before (?click=late: at the end of the next frame);
    the camera first moves at the second update either way. Every key change must still
    land on its update."""
    from totter.browser.exact import engine_prediction

    masks = finishing(360)
    run = play(f"load=200&click={click}", masks, 360)
    want = engine_prediction(masks, 360)
    assert (run.status, run.distance, run.updates) == (want.status, want.distance, 360), run
    (*_, session) = server.app.state.layout_sessions
    assert session.pre_click_updates == 0
    assert session.applied[:360] == [int(m) for m in masks]


def test_a_stuck_intro_is_never_read_as_a_result(play):
    """A load that keeps drawing its intro panel (it says "100 metres") while the game
    runs: a lost step, never a finish read off the intro."""
    run = play("load=200&intro=stuck", finishing(400), 400)
    assert run.status == "error" and math.isnan(run.distance), run
    assert run.error.startswith("lost step with the page at update"), run.error


def test_a_help_panel_mid_run_is_a_lost_step(play):
    """The help panel (light, and it says "50 metres") pauses the game mid-run: the page
    has left the engine's path, and no result is read off the panel."""
    run = play("load=200&help=100", finishing(400), 400)
    assert run.status == "error" and math.isnan(run.distance), run
    assert run.error.startswith("lost step with the page at update"), run.error


@pytest.mark.parametrize("in_page", [True, False])
def test_the_start_clicks_every_millisecond_from_inside_the_page_or_from_playwright(
    play, server, monkeypatch, in_page
):
    """The start's clicks come from inside the page (one call a frame) where its clock
    can be run from there, else from Playwright a millisecond at a time; either way the
    first click that counts comes before any update, and every key lands on its update."""
    import totter.browser.exact as exact

    used: list[bool] = []
    click_until = exact.Play.click_until

    def spy(self, t_ms, x, y):
        click_until(self, t_ms, x, y)
        used.append(bool(self.page_clock))

    monkeypatch.setattr(exact.Play, "click_until", spy)
    if not in_page:
        monkeypatch.setattr(exact, "HAS_PAGE_CLOCK_JS", "() => false")
    masks = finishing(120)
    run = play("load=200", masks, 120)
    want = exact.engine_prediction(masks, 120)
    assert (run.status, run.distance, run.updates) == (want.status, want.distance, 120), run
    assert used and set(used) == {in_page}
    (*_, session) = server.app.state.layout_sessions
    assert session.pre_click_updates == 0
    assert session.applied[:120] == [int(m) for m in masks]


def _in_own_thread(work):
    """``work(browser)`` with a Chromium of its own, in a thread of its own (the module's
    player holds this thread's Playwright); its result."""
    import threading

    from playwright.sync_api import sync_playwright

    from totter.browser.interface import CHROMIUM_ARGS, chromium_path

    out: list = []

    def run() -> None:
        with sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path=chromium_path(), args=list(CHROMIUM_ARGS))
            try:
                out.append(work(browser))
            except BaseException as exc:  # handed to the test's thread
                out.append(exc)
            finally:
                browser.close()

    thread = threading.Thread(target=run)
    thread.start()
    thread.join(timeout=120)
    assert out, "the browser thread did not finish"
    if isinstance(out[0], BaseException):
        raise out[0]
    return out[0]


def _has_webgl() -> bool:
    return _in_own_thread(
        lambda b: b.new_page().evaluate("!!document.createElement('canvas').getContext('webgl')")
    )


@pytest.mark.parametrize("keep", [True, False])
def test_a_webgl_canvas_copy_is_blank_once_shown_unless_its_picture_is_kept(server, keep):
    """?gl=1 shows the picture on a WebGL canvas, as the real page does: a copy of it made
    after the browser has shown the frame (here: after a screenshot) is blank, unless the
    page's WebGL keeps its picture, as exact play has it do (KEEP_PICTURE_JS)."""
    import totter.browser.exact as exact
    from totter.browser.page import screenshot

    if not _has_webgl():
        pytest.skip("this Chromium has no WebGL")

    def look(browser):
        context = browser.new_context(viewport={"width": 800, "height": 600})
        if keep:
            context.add_init_script(exact.KEEP_PICTURE_JS)
        page = context.new_page()
        page.clock.install(time=1000)
        page.clock.pause_at(1001)
        page.goto(f"{server.url}/qwop-layout?load=0&gl=1", wait_until="load")
        for _ in range(50):
            page.clock.run_for(16)
        box = page.locator("#gameContent canvas").first.bounding_box()
        shown = screenshot(page, box, 1.0)
        copied = exact.grab_canvas(page, "#gameContent canvas", shown.size)
        return page.evaluate("document.body.dataset.gl"), shown, copied

    kind, shown, copied = _in_own_thread(look)
    assert kind == "webgl"
    if keep:
        import numpy as np

        assert copied is not None
        diff = np.abs(np.asarray(copied, np.int16) - np.asarray(shown, np.int16))
        assert int(diff.max()) <= exact.GRAB_TOLERANCE
    else:
        assert copied is None  # blank: the picture went once shown


def test_exact_play_copies_the_webgl_canvas(play, server, monkeypatch):
    import totter.browser.exact as exact

    if not _has_webgl():
        pytest.skip("this Chromium has no WebGL")
    copies: list[bool] = []  # per copy: whether it held a picture
    grab = exact.grab_canvas

    def spy(page, selector, size):
        image = grab(page, selector, size)
        copies.append(image is not None)
        return image

    monkeypatch.setattr(exact, "grab_canvas", spy)
    masks = finishing(240)
    run = play("load=200&gl=1", masks, 240)
    want = exact.engine_prediction(masks, 240)
    assert (run.status, run.distance, run.updates) == (want.status, want.distance, 240), run
    assert len(copies) > 10 and all(copies)


def test_where_copies_come_out_blank_exact_play_looks_by_screenshots(play, server, monkeypatch):
    import totter.browser.exact as exact

    shots: list[float] = []
    screenshot = exact.screenshot

    def counted(page, box, scale=1.0, cdp=None):
        shots.append(scale)
        return screenshot(page, box, scale, cdp)

    monkeypatch.setattr(exact, "grab_canvas", lambda page, selector, size: None)
    monkeypatch.setattr(exact, "screenshot", counted)
    masks = finishing(240)
    run = play("load=200&gl=1", masks, 240)
    want = exact.engine_prediction(masks, 240)
    assert (run.status, run.distance, run.updates) == (want.status, want.distance, 240), run
    assert sum(scale < 1.0 for scale in shots) > 10  # the reduced looks, by screenshot
