"""Fixtures for the browser interface tests: a live ``totter serve`` and skips."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest

pytest.importorskip(
    "starlette", reason="the browser tests need the web extra (pip install totter[web])"
)

HERE = Path(__file__).parent
CHROMIUM = os.environ.get("TOTTER_CHROMIUM", "/usr/bin/chromium")


def browser_missing() -> str | None:
    """Why the browser tests cannot run here, or None."""
    try:
        import playwright.sync_api  # noqa: F401
        import pytesseract  # noqa: F401
    except ImportError as exc:
        return f"{exc.name} is not installed (pip install totter[web])"
    if not Path(CHROMIUM).exists():
        return f"no Chromium at {CHROMIUM} (apt-get install chromium)"
    if shutil.which("tesseract") is None:
        return "no tesseract (apt-get install tesseract-ocr)"
    return None


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    reason = browser_missing()
    if reason is None:
        return
    for item in items:
        if item.get_closest_marker("browser") and HERE in Path(item.fspath).parents:
            item.add_marker(pytest.mark.skip(reason=reason))


@pytest.fixture(scope="session")
def server():
    from totter.web.server import ServerThread

    srv = ServerThread().start()
    yield srv
    srv.stop()


@pytest.fixture(scope="module")
def player(server):
    """A player for one test module (a thread runs one sync Playwright at a time)."""
    reason = browser_missing()
    if reason is not None:
        pytest.skip(reason)
    from totter.browser.interface import BrowserPlayer, PageProfile

    with BrowserPlayer(PageProfile.totter(server.url)) as p:
        yield p
