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
