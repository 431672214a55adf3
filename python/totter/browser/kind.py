"""The ``browser`` evaluator kind's own settings: the page a trial plays on, and how.

A trial that says ``evaluator = "browser"`` holds a :class:`BrowserSettings` as its
``evaluator_settings`` (:mod:`totter.evaluation.registry` names this class; nothing in the
core imports it). The settings are written at the top level of a trial's TOML and stored
JSON, as they were before each kind held its own: ``page``, ``url`` and, only when set,
``exact``. This module is light (no Playwright, no Pillow): a study that names the kind
loads it to check its arms before any browser starts.

It also holds the one rule of exact play (:func:`exact_play_problem`), which the trial's
check, the evaluator and ``totter play-in-browser`` all apply.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar
from urllib.parse import urlsplit

from totter.experiments.tomllines import ConfigError

#: Page layouts a browser trial knows by name.
PAGES = ("totter", "qwop")
#: Most pages a browser evaluator plays at once (``--pages``).
MAX_PAGES = 16


def exact_play_problem(page: str, url: str | None) -> str | None:
    """Why a page cannot be played exactly, or None where it can (the one rule).

    Exact play runs the page's own game loop under a paused browser clock, so the page
    must run its game itself: the real QWOP page or our ``/qwop-layout`` (``page="qwop"``).
    Our ``/play`` page steps its game on the server, in real time, and cannot be paused.

    Args:
        page: The layout name of the page that will be played (``"totter"``, ``"qwop"``
            or ``"other"``).
        url: The page's address, if given.
    """
    path = urlsplit(url).path.rstrip("/") if url else ""
    if page == "totter" or path.endswith("/play"):
        return (
            "exact play needs a page that runs the game in its own loop: the real QWOP "
            "page or our /qwop-layout (--page qwop --url URL); our /play page runs it on "
            "the server, in real time"
        )
    return None


def exact_page(page: str, url: str | None) -> tuple[str, str | None]:
    """The page an evaluator plays exactly for these settings, as (layout, url).

    Without a url, the evaluator serves the page itself: for exact play that is our own
    ``/qwop-layout``, a page of the ``qwop`` layout that runs its own loop.
    """
    return ("qwop", None) if page == "totter" and url is None else (page, url)


@dataclass(frozen=True)
class BrowserSettings:
    """How a browser trial plays its genomes.

    Attributes:
        page: The page's layout: ``totter`` (our play page) or ``qwop`` (the real HTML5
            QWOP page, at ``url``).
        url: The page; ``None`` with ``page = "totter"`` starts our own server. Needed
            for ``page = "qwop"``.
        exact: Play each genome exactly (the page's own loop under a paused browser
            clock, keys between updates; see docs/browser.md): every evaluation is then
            the engine's. Our own server's page is then ``/qwop-layout``; with
            ``page = "qwop"`` the page at ``url``.

    Raises:
        ConfigError: Naming the setting, for a value of the wrong kind.
    """

    page: str = "totter"
    url: str | None = None
    exact: bool = False

    #: Settings stored only when they differ from their default (stores made before
    #: ``exact`` existed keep their identities).
    STORED_ONLY_WHEN_SET: ClassVar[tuple[str, ...]] = ("exact",)
    #: Most pages played at once (a browser evaluator's ``threads``).
    MAX_PAGES: ClassVar[int] = MAX_PAGES

    def __post_init__(self) -> None:
        if not isinstance(self.page, str) or self.page not in PAGES:
            raise ConfigError(f"unknown page {self.page!r} (valid: {', '.join(PAGES)})", "page")
        if self.url is not None and (not isinstance(self.url, str) or not self.url.strip()):
            raise ConfigError(f"url must be the address of a page, got {self.url!r}")
        if not isinstance(self.exact, bool):
            raise ConfigError("exact must be true or false", "exact")

    def check(self, trial: Any) -> None:
        """The rules between these settings and the rest of the trial.

        Raises:
            ConfigError: For exact play of a page that cannot be played so, a ``qwop``
                page without its url, or a controller (which needs the game's state).
        """
        if self.exact and (problem := exact_play_problem(*exact_page(self.page, self.url))):
            raise ConfigError(problem)
        if self.page == "qwop" and self.url is None:
            raise ConfigError('page = "qwop" needs the url of the page with the game')
        if trial.representation.startswith("controller"):
            raise ConfigError(
                "the browser evaluator plays key schedules; a controller needs the game's "
                "state every update, which only the engine gives"
            )

    def describe(self, trial: Any) -> str:
        """What a trial of these settings says it does before it plays."""
        where = self.url or "our own play page"
        how = (
            "exactly, update by update under a paused browser clock (faster than real time)"
            if self.exact
            else f"in real time: up to {trial.time_limit_seconds:g} s each"
        )
        return f"playing every genome on {where} ({self.page} layout) {how}"
