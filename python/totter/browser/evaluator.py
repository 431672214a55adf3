"""A GA evaluator that plays every genome on a QWOP page, as the paper's Totter did.

Slow by nature (one run at a time, in real time: a 45 s limit means up to 45 s per
genome), but it lets a GA run against any QWOP page the interface can read.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Sequence
from types import TracebackType
from typing import Any

from totter.browser.interface import BrowserPlayer, PageProfile
from totter.game import DEFAULT_MAX_UPDATES

log = logging.getLogger(__name__)


class BrowserEvaluator:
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
        url: The page; None starts our own ``totter serve`` page on a free port.
        profile: How to read the page (default: our play page's layout at ``url``).
        headless: Run Chromium without a window.
        executable_path: The Chromium to launch.
    """

    def __init__(
        self,
        representation: Any,
        fitness: str = "paper",
        max_updates: int = DEFAULT_MAX_UPDATES,
        *,
        url: str | None = None,
        profile: PageProfile | None = None,
        headless: bool = True,
        executable_path: str | None = None,
    ) -> None:
        from totter.evaluation.base import check_settings
        from totter.fitness import get_fitness
        from totter.gaits import get_representation

        self.representation = get_representation(representation)
        self.max_updates = check_settings(fitness, max_updates)
        self.fitness = fitness
        self._fitness_fn = get_fitness(fitness)
        self.url = url
        self._profile = profile
        self.headless = headless
        self.executable_path = executable_path
        self._server: Any = None
        self._player: BrowserPlayer | None = None
        self._owner = True
        #: Genomes evaluated so far.
        self.count = 0
        #: The :class:`~totter.browser.interface.BrowserRun` of every evaluation, in order.
        self.runs: list[Any] = []

    # ------------------------------------------------------------ lifecycle

    def _ensure_player(self) -> BrowserPlayer:
        if self._player is not None:
            return self._player
        profile = self._profile
        if profile is None:
            if self.url is None:
                from totter.web.server import ServerThread

                self._server = ServerThread().start()
                profile = PageProfile.totter(self._server.url)
            else:
                profile = PageProfile.totter_at(self.url)
        elif self.url is not None:
            profile = profile.with_url(self.url)
        player = BrowserPlayer(
            profile, headless=self.headless, executable_path=self.executable_path
        )
        try:
            player.open()
        except Exception:
            if self._server is not None:  # do not leave a server behind
                self._server.stop()
                self._server = None
            raise
        self._player = player
        return player

    def close(self) -> None:
        """Close the browser and any server this evaluator started."""
        if not self._owner:
            return
        if self._player is not None:
            self._player.close()
            self._player = None
        if self._server is not None:
            self._server.stop()
            self._server = None

    def __enter__(self) -> BrowserEvaluator:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    def variant(
        self, *, fitness: str | None = None, max_updates: int | None = None
    ) -> BrowserEvaluator:
        """An evaluator like this one with another fitness and/or limit, sharing its browser."""
        other = BrowserEvaluator(
            self.representation,
            fitness=self.fitness if fitness is None else fitness,
            max_updates=self.max_updates if max_updates is None else max_updates,
            url=self.url,
            profile=self._profile,
            headless=self.headless,
            executable_path=self.executable_path,
        )
        other._player = self._ensure_player()
        other._owner = False
        return other

    # ------------------------------------------------------------ evaluation

    def evaluate(self, genomes: Sequence[Any]) -> list[Any]:
        """Play every genome, one after another; results are in the same order."""
        from totter.evaluation import Evaluation

        out = []
        for i, genome in enumerate(genomes):
            try:
                schedule = self.representation.decode(genome)
            except (ValueError, TypeError, KeyError, IndexError) as exc:
                log.warning("genome %d does not decode: %s", i, exc)
                out.append(Evaluation.failure(f"decode: {exc}"))
                continue
            try:
                player = self._ensure_player()
                run = player.play(schedule.masks, self.max_updates, intro=schedule.intro)
            except Exception as exc:  # failure is data: no browser, no page, no server
                log.warning("genome %d could not be played: %s", i, exc)
                out.append(Evaluation.failure(f"browser: {exc}"))
                continue
            self.runs.append(run)
            out.append(self._score(Evaluation, run))
        self.count += len(genomes)
        return out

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
            f"max_updates={self.max_updates}, url={self.url!r})"
        )
