"""Suite-wide hooks: tests marked ``browser`` are skipped, with the reason, where
Chromium, Tesseract or the web extra is missing."""

from __future__ import annotations

import pytest


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    browser_tests = [item for item in items if item.get_closest_marker("browser")]
    if not browser_tests:
        return
    try:
        from totter.browser.interface import missing_requirement
    except ImportError as exc:
        reason: str | None = f"{exc.name} is not installed (pip install totter[web])"
    else:
        reason = missing_requirement()
    if reason is None:
        return
    for item in browser_tests:
        item.add_marker(pytest.mark.skip(reason=reason))
