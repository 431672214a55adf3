"""Every play has a deadline: a page that hangs is one error run, never a hang."""

from __future__ import annotations

import math
import time
from urllib.parse import quote

import pytest

pytestmark = pytest.mark.browser

#: A page in the QWOP layout whose click handler never returns.
HANGING = "data:text/html," + quote(
    "<div id='gameContent'><canvas width='640' height='400'></canvas></div>"
    "<script>document.querySelector('canvas').addEventListener('mousedown',"
    " () => { for (;;) {} });</script>"
)


def needs_browser():
    from totter.browser.interface import missing_requirement

    if (reason := missing_requirement()) is not None:
        pytest.skip(reason)


@pytest.mark.parametrize("exact", [True, False], ids=["exact", "real-time"])
def test_a_page_whose_click_never_returns_is_one_error_run(exact):
    needs_browser()
    from totter.browser.interface import BrowserPlayer, PageProfile

    profile = PageProfile.qwop(HANGING)
    with BrowserPlayer(profile, exact=exact, start_timeout=3, end_timeout=3) as player:
        t0 = time.monotonic()
        run = player.play([2], 30)
        took = time.monotonic() - t0
        assert run.status == "error" and math.isnan(run.distance), run
        assert "did not answer" in run.error or "did not start" in run.error, run.error
        assert took < player.play_budget(30) + 30  # stopped, not left waiting
        # The player starts a fresh browser for the next play.
        again = player.play([2], 30)
        assert again.status == "error"


def test_the_watchdog_kills_only_its_own_browser():
    from totter.browser.watchdog import kill_marked, marked_processes, new_marker

    a, b = new_marker(), new_marker()
    assert a != b and marked_processes(a) == [] and kill_marked(a) == 0


def test_a_huge_canvas_and_a_missing_page_are_one_clear_error(server):
    needs_browser()
    from totter.browser.interface import BrowserPlayer, PageProfile

    huge = "data:text/html," + quote(
        "<div id='gameContent'><canvas width='16000' height='400'"
        " style='width:16000px;height:400px'></canvas></div>"
    )
    with BrowserPlayer(PageProfile.qwop(huge), exact=True, start_timeout=10) as player:
        run = player.play([2], 30)
        assert run.status == "error" and "16000 x 400 px" in run.error, run.error
        player.profile = PageProfile.qwop(f"{server.url}/no-such-page")
        run = player.play([2], 30)
        assert run.status == "error" and "HTTP 404" in run.error, run.error


def test_a_window_without_a_display_is_one_error(monkeypatch):
    needs_browser()
    from totter.browser.interface import BrowserPlayer, BrowserStartError, PageProfile

    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    player = BrowserPlayer(PageProfile.qwop("http://127.0.0.1:9/"), headless=False)
    with pytest.raises(BrowserStartError, match="needs a display"):
        player.open()


def test_a_video_too_large_for_the_disk_is_refused_before_the_play(tmp_path, monkeypatch):
    import shutil

    from totter.browser.interface import check_video_disk

    usage = shutil.disk_usage(tmp_path)
    monkeypatch.setattr(shutil, "disk_usage", lambda _: usage._replace(free=10 * 2**20))
    with pytest.raises(ValueError, match=r"keeps 108001 frames.*GiB on disk"):
        check_video_disk(tmp_path / "v.gif", 108_000, 1)
    check_video_disk(tmp_path / "v.gif", 30, 1)  # 31 frames fit in 10 MiB
