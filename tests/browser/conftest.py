"""Fixtures for the browser interface tests: a live ``totter serve`` and skips."""

from __future__ import annotations

import pytest

pytest.importorskip(
    "starlette", reason="the browser tests need the web extra (pip install totter[web])"
)


@pytest.fixture(scope="session")
def server():
    from totter.web.server import ServerThread

    srv = ServerThread().start()
    yield srv
    srv.stop()


@pytest.fixture(scope="module")
def player(server):
    """A player for one test module (a thread runs one sync Playwright at a time)."""
    from totter.browser.interface import BrowserPlayer, PageProfile, missing_requirement

    reason = missing_requirement()
    if reason is not None:
        pytest.skip(reason)

    with BrowserPlayer(PageProfile.totter(server.url)) as p:
        yield p
