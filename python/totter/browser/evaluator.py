"""A GA evaluator that plays every genome on a QWOP page, as the paper's Totter did.

Slow by nature (one run at a time, in real time: a 45 s limit means up to 45 s per
genome), but it lets a GA run against any QWOP page the interface can read.
"""

from __future__ import annotations

import contextlib
import logging
import math
from collections.abc import Callable, Sequence
from typing import Any

from totter.browser.interface import BrowserPlayer, PageProfile
from totter.browser.kind import MAX_PAGES, PAGES, exact_page, exact_play_problem
from totter.closing import Closing
from totter.errors import InputError
from totter.evaluation.base import EvaluatorFailedError, Variants
from totter.game import DEFAULT_MAX_UPDATES

log = logging.getLogger(__name__)

#: Genomes in a row whose runs fail (after a retry each) before the evaluator gives up.
MAX_FAILURES_IN_A_ROW = 3


class BrowserFailedError(EvaluatorFailedError):
    """The browser or the page failed run after run (a trial stops; what is stored stays)."""


class BrowserEvaluator(Closing, Variants):
    """Evaluate genomes by playing them in headless Chromium (the ``Evaluator`` protocol).

    Each genome is decoded to its key schedule, played on a freshly loaded page
    (the first game after a page load, as our engine models it) and scored with the
    fitness function from the distance and time the page shows. A genome that fails
    to decode or a run the interface cannot read becomes an ``"error"`` evaluation
    with the worst fitness.

    Args:
        representation: A representation name (see ``totter.gaits.REPRESENTATIONS``)
            or instance.
        fitness: A fitness name (see ``totter.fitness.FITNESS``).
        max_updates: Time limit per run in updates (1350 = 45 s of real time).
        url: The page; None starts our own ``totter serve`` page on a free port (for
            ``page="totter"``).
        page: The page's layout when no ``profile`` is given: ``"totter"`` (our play
            page) or ``"qwop"`` (the real QWOP page, :meth:`PageProfile.qwop`; needs
            ``url``).
        profile: How to read the page (overrides ``page``).
        headless: Run Chromium without a window.
        executable_path: The Chromium to launch.
        exact: Play each genome exactly (:mod:`totter.browser.exact`): the page's own
            loop under a paused browser clock, so every evaluation is the engine's, and
            faster than real time. Our own server's page is then ``/qwop-layout`` (its
            ``/play`` page steps the game on the server and cannot be played exactly).
    """

    #: A variant plays on the same page, read the same way (and shares the browser).
    kept_settings = ("url", "page", "profile", "headless", "executable_path", "exact", "pages")

    def __init__(
        self,
        representation: Any,
        fitness: str = "paper",
        max_updates: int = DEFAULT_MAX_UPDATES,
        *,
        url: str | None = None,
        page: str = "totter",
        profile: PageProfile | None = None,
        headless: bool = True,
        executable_path: str | None = None,
        exact: bool = False,
        pages: int = 1,
    ) -> None:
        from totter.evaluation.base import check_settings
        from totter.fitness import get_fitness
        from totter.gaits import get_representation

        self.representation = get_representation(representation)
        self.max_updates = check_settings(fitness, max_updates)
        self.fitness = fitness
        self._fitness_fn = get_fitness(fitness)
        if page not in PAGES:
            raise InputError(f"unknown page {page!r} (valid: {', '.join(PAGES)})")
        if page == "qwop" and url is None and profile is None:
            raise InputError("the qwop page layout needs the page's url")
        self.url = url
        self.page = page
        self.profile = profile
        if exact and profile is None and (problem := exact_play_problem(*exact_page(page, url))):
            raise InputError(problem)
        if isinstance(pages, bool) or not isinstance(pages, int) or not 1 <= pages <= MAX_PAGES:
            raise InputError(f"pages must be an integer in 1..{MAX_PAGES}, got {pages!r}")
        self.pages = pages
        self._pool: Any = None
        self.headless = headless
        self.executable_path = executable_path
        self.exact = bool(exact)
        self._server: Any = None
        self._player: BrowserPlayer | None = None
        self._parent: BrowserEvaluator | None = None  # a variant plays on its browser
        #: Genomes evaluated so far.
        self.count = 0
        #: The :class:`~totter.browser.interface.BrowserRun` of every evaluation, in order.
        self.runs: list[Any] = []
        #: Called with each genome's ``Evaluation`` as soon as it is played (progress).
        self.on_evaluation: Callable[[Any], None] | None = None
        self._failures = 0  # browser failures in a row

    # ------------------------------------------------------------ lifecycle

    def _ensure_player(self) -> BrowserPlayer:
        if self._parent is not None:
            return self._parent._ensure_player()
        if self._player is not None:
            return self._player
        player = self._new_player()
        try:
            player.open()
        except Exception:
            if self._server is not None:  # do not leave a server behind
                self._server.stop()
                self._server = None
            raise
        self._player = player
        return player

    def _new_player(self) -> BrowserPlayer:
        """A player (not opened) for this evaluator's page."""
        profile = self.profile
        if profile is None and self.page == "qwop":
            profile = PageProfile.qwop(str(self.url))
        elif profile is None:
            if self.url is None:
                from totter.web.server import ServerThread

                if self._server is None:  # kept when the browser restarts
                    self._server = ServerThread().start()
                if self.exact:  # the page that runs the game in its own loop
                    profile = PageProfile.qwop(f"{self._server.url}/qwop-layout?load=0")
                else:
                    profile = PageProfile.totter(self._server.url)
            else:
                profile = PageProfile.totter_at(self.url)
        elif self.url is not None:
            profile = profile.with_url(self.url)
        return BrowserPlayer(
            profile, headless=self.headless, executable_path=self.executable_path, exact=self.exact
        )

    def _ensure_pool(self) -> Any:
        root = self._root()
        if root._pool is None:
            from totter.browser.pages import PagePool

            root._new_player()  # starts the server, where one is needed, in this thread
            root._pool = PagePool(root._new_player, root.pages)
        return root._pool

    def close(self) -> None:
        """Close the browser and any server this evaluator started."""
        if self._parent is not None:  # the browser is the parent's
            return
        if self._player is not None:
            self._player.close()
            self._player = None
        if self._pool is not None:
            self._pool.close()
            self._pool = None
        if self._server is not None:
            self._server.stop()
            self._server = None

    def variant(
        self, *, fitness: str | None = None, max_updates: int | None = None
    ) -> BrowserEvaluator:
        """An evaluator like this one with another fitness and/or limit, sharing its browser.

        The browser starts when either of them first plays a genome (a resumed trial
        whose evaluations are all stored needs none).
        """
        other = super().variant(fitness=fitness, max_updates=max_updates)
        other._parent = self if self._parent is None else self._parent
        return other

    # ------------------------------------------------------------ evaluation

    #: Each evaluation is reported as it ends (``on_each``), so a store commits it then.
    reports_each = True

    def evaluate(
        self, genomes: Sequence[Any], on_each: Callable[[int, Any], None] | None = None
    ) -> list[Any]:
        """Play every genome (on :attr:`pages` pages at once); results in the same order.

        Args:
            genomes: The batch.
            on_each: Called with (position, Evaluation) in genome order as soon as an
                evaluation and all before it are played (a run takes up to the time limit
                of wall time: a store commits each one as it comes). :attr:`on_evaluation`
                is called with each one at the same moment, after ``on_each``.
        """
        from totter.evaluation import Evaluation

        schedules: list[Any] = []
        for i, genome in enumerate(genomes):
            try:
                schedules.append(self.representation.decode(genome))
            except (ValueError, TypeError, KeyError, IndexError) as exc:
                log.warning("genome %d does not decode: %s", i, exc)
                schedules.append(Evaluation.failure(f"decode: {exc}"))
        if self._root().pages == 1:
            out = []
            for i, item in enumerate(schedules):
                ev = item if isinstance(item, Evaluation) else self._play(Evaluation, i, item)
                out.append(ev)
                self._counted(i, ev, on_each)
        else:
            jobs = [self._job(Evaluation, i, item) for i, item in enumerate(schedules)]
            out = self._ensure_pool().run(jobs, lambda i, ev: self._counted(i, ev, on_each))
        self.count += len(genomes)
        return out

    def _job(self, evaluation: Any, i: int, item: Any) -> Callable[[Any], Any]:
        if isinstance(item, evaluation):
            return lambda seat: item
        return lambda seat: self._play(evaluation, i, item, seat)

    def _counted(self, i: int, ev: Any, on_each: Callable[[int, Any], None] | None) -> None:
        """Evaluation ``i`` played: the failure rule, then ``on_each``, then :attr:`on_evaluation`.

        The failure that ends a trial is raised before it is reported, so it is not stored
        (a resume plays that genome again).
        """
        root = self._root()
        if ev.status == "error" and not ev.error.startswith("decode"):
            root._failures += 1
            if root._failures >= MAX_FAILURES_IN_A_ROW:
                raise BrowserFailedError(
                    f"{root._failures} genomes in a row could not be played or read "
                    f"({ev.error}); stopping rather than storing more errors"
                )
        elif ev.status != "error":
            root._failures = 0
        if on_each is not None:
            on_each(i, ev)
        if self.on_evaluation is not None:
            self.on_evaluation(ev)

    def _play(self, evaluation: Any, i: int, schedule: Any, seat: Any = None) -> Any:
        """Play one schedule; a failed run is retried once on a fresh browser."""
        for attempt in (1, 2):
            try:
                player = seat.player() if seat is not None else self._ensure_player()
                run = player.play(schedule, self.max_updates)
            except Exception as exc:  # failure is data: no browser, no page, no server
                log.warning("genome %d could not be played: %s", i, exc)
                ev = evaluation.failure(f"browser: {exc}")
            else:
                self.runs.append(run)
                ev = self._score(evaluation, run)
                if run.status != "error":
                    return ev
            if attempt == 1:
                if seat is not None:
                    seat.restart()
                else:
                    self._restart()
        return ev

    def _root(self) -> BrowserEvaluator:
        return self if self._parent is None else self._parent

    def _restart(self) -> None:
        """Close the browser (not the server), so that the next run starts a fresh one."""
        root = self._root()
        if root._player is not None:
            with contextlib.suppress(Exception):
                root._player.close()
            root._player = None

    def _score(self, evaluation: Any, run: Any) -> Any:
        if run.status == "error":
            log.warning("browser run failed: %s", run.error)
            return evaluation.failure(f"browser: {run.error}")
        if not (math.isfinite(run.distance) and math.isfinite(run.game_seconds)):
            return evaluation.failure(f"browser read distance={run.distance}")
        try:
            fit = float(
                self._fitness_fn(run.distance, run.game_seconds, finished=run.status == "finished")
            )
        except ValueError as exc:
            return evaluation.failure(f"fitness: {exc}")
        if not math.isfinite(fit):
            return evaluation.failure(f"fitness is {fit}")
        return evaluation(fit, run.distance, run.game_seconds, run.status, run.updates)

    def __repr__(self) -> str:
        return (
            f"BrowserEvaluator({self.representation.name!r}, fitness={self.fitness!r}, "
            f"max_updates={self.max_updates}, url={self.url!r}, exact={self.exact})"
        )


def from_settings(settings: Any, threads: int | None = 1) -> BrowserEvaluator:
    """The browser evaluator of a trial's settings (the ``"browser"`` evaluator kind).

    Args:
        settings: ``representation``, ``fitness``, ``max_updates`` and
            ``evaluator_settings`` (a :class:`~totter.browser.kind.BrowserSettings`), as a
            :class:`~totter.experiments.config.TrialConfig` has them.
        threads: Pages played at once (each its own browser, in a thread of its own).
    """
    own = settings.evaluator_settings
    return BrowserEvaluator(
        settings.representation,
        fitness=settings.fitness,
        max_updates=settings.max_updates,
        url=own.url,
        page=own.page,
        exact=own.exact,
        pages=threads or 1,
    )
