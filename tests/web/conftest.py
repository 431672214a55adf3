"""Fixtures for the web app tests: gait files, a live server, headless Chromium."""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

import pytest

pytest.importorskip(
    "starlette", reason="the web tests need the web extra (pip install totter[web])"
)
pytest.importorskip("uvicorn", reason="the web tests need the web extra (pip install totter[web])")

HERE = Path(__file__).parent
CHROMIUM = os.environ.get("TOTTER_CHROMIUM", "/usr/bin/chromium")
CHROMIUM_ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]


def browser_missing() -> str | None:
    """Why the browser tests cannot run here, or None."""
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        return "playwright is not installed (pip install totter[web])"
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


def write_gait(path: Path, representation: str, genome: list, **extra: object) -> Path:
    """A gait file, through totter.gaits when it is installed."""
    try:
        from totter.gaits import save_gait
    except ImportError:
        save_gait = None
    if save_gait is not None:
        return save_gait(path, representation, genome, **extra)
    from totter.game import GAME_VERSION

    masks = {"Q": 8, "W": 4, "O": 2, "P": 1}
    sched = [masks[g] for g in genome for _ in range(5)]
    obj = {"representation": representation, "genome": genome, "game_version": GAME_VERSION}
    path.write_text(json.dumps({**obj, "schedule": sched, **extra}))
    return path


@pytest.fixture(scope="session")
def gait_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("web")
    d = root / "gaits"
    d.mkdir()
    write_gait(d / "fall_o.json", "keystroke", ["O"], fitness=0.5, note="holds O")
    write_gait(d / "shuffle.json", "keystroke", ["Q", "W", "P", "O", "W", "Q"], fitness=1.0)
    (d / "broken.json").write_text("{not json")
    (root / "secret.json").write_text(json.dumps({"secret": "outside the gait folder"}))
    return d


@pytest.fixture(scope="session")
def server(gait_dir: Path):
    from totter.web.server import ServerThread

    srv = ServerThread(gaits=gait_dir).start()
    yield srv
    srv.stop()


@pytest.fixture(scope="module")
def browser():
    """Chromium for one test module (a thread runs one sync Playwright at a time)."""
    reason = browser_missing()
    if reason is not None:
        pytest.skip(reason)
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, headless=True, args=CHROMIUM_ARGS)
        yield b
        b.close()


@pytest.fixture
def page(browser):
    ctx = browser.new_context(viewport={"width": 900, "height": 700})
    pg = ctx.new_page()
    errors: list[str] = []
    pg.on("pageerror", lambda e: errors.append(str(e)))
    pg.js_errors = errors  # type: ignore[attr-defined]
    yield pg
    ctx.close()
