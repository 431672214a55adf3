"""Progress of runs: the one Rich progress set-up, rates, and a stored run's outcome.

The CLI's ``evolve`` bar and both experiment executors (local processes and Dask) draw
with :func:`make_progress`; the executors count trials and evaluations of a stored run
with :class:`RunProgress`, which also gives the :class:`RunOutcome` they return.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from totter.experiments.store import Store

#: Seconds between two reads of the store for the display.
REFRESH_SECONDS = 0.25


def make_progress(
    console: Any,
    *,
    enabled: bool = True,
    label: str = "[bold]{task.description}",
    counts: bool = True,
    elapsed: bool = True,
    transient: bool = False,
) -> Any:
    """A ``rich.progress.Progress``: label, bar, [done/total], info field, [elapsed time].

    Every task needs an ``info`` field (the text after the bar).

    Args:
        console: The ``rich.console.Console`` to draw on.
        enabled: False draws nothing.
        label: The text before the bar (``{task.description}`` by default).
        counts: Show ``done/total`` after the bar.
        elapsed: Show the elapsed time last.
        transient: Erase the display when it ends.
    """
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    columns: list[Any] = [TextColumn(label), BarColumn()]
    if counts:
        columns.append(MofNCompleteColumn())
    columns.append(TextColumn("{task.fields[info]}"))
    if elapsed:
        columns.append(TimeElapsedColumn())
    return Progress(*columns, console=console, disable=not enabled, transient=transient)


def rate_text(n: int, seconds: float, unit: str = " eval/s", slow_unit: str = " s/eval") -> str:
    """``n`` things in ``seconds`` as a rate, or as seconds each when below one a second."""
    rate = n / max(seconds, 1e-9)
    return f"{rate:,.0f}{unit}" if rate >= 1 or n == 0 else f"{1 / rate:.1f}{slow_unit}"


def speed_text(n: int, seconds: float, best: float) -> str:
    """The info of an evaluations bar: the rate and the best fitness so far."""
    best_text = f"{best:.2f}" if math.isfinite(best) else "-"
    return f"{rate_text(n, seconds)}  best so far {best_text}"


def expected_evaluations(config: dict[str, Any]) -> int:
    """Evaluations (both phases) of a stored trial's config: its budget and its pool."""
    seeding = config["pool"] if config["init"] == "seeded" else 0
    return int(config["evaluations"]) + int(seeding)


@dataclass
class RunOutcome:
    """How a study run ended.

    Attributes:
        run_dir: The run directory.
        done: Trials finished (in total, including earlier runs).
        total: Trials in the study.
        interrupted: Whether the user stopped it.
        wall_seconds: Wall time of this invocation.
        evaluations: Evaluations (both phases) computed or replayed in this invocation.
        lanes: The engine's lane counters over the run's processes
            (:class:`totter.game.LaneCounters`; ``None`` where they are not gathered,
            as on Dask).
    """

    run_dir: Path
    done: int
    total: int
    interrupted: bool
    wall_seconds: float
    evaluations: int
    lanes: Any = None


class RunProgress:
    """The trials and evaluations of a stored run: its display, counts and outcome.

    Args:
        run_dir: The run directory.
        store: The run's open store (read once, here).
        console: The console to draw on.
        enabled: Whether to draw.
        note: The evaluations bar's info until the first update.
    """

    def __init__(
        self, run_dir: Path, store: Store, console: Any, *, enabled: bool, note: str = ""
    ) -> None:
        self.run_dir = run_dir
        self.start = self.rate_start = time.perf_counter()
        trials = store.trials()
        self.total = len(trials)
        self.done = sum(1 for t in trials if t.status == "done")
        self.total_evaluations = sum(expected_evaluations(t.config) for t in trials)
        self.evaluations0 = sum(n for n, _ in store.progress().values())
        self.display = make_progress(console, enabled=enabled)
        self._trials = self.display.add_task(
            "trials", total=self.total, completed=self.done, info=""
        )
        self._evaluations = self.display.add_task(
            "evaluations", total=self.total_evaluations, completed=self.evaluations0, info=note
        )
        self._last_read = 0.0

    def restart_clock(self) -> None:
        """Measure rates from now (e.g. once a cluster is up)."""
        self.rate_start = time.perf_counter()

    def show(self, evaluations: int, best: float) -> None:
        """Draw ``evaluations`` stored in all, the best fitness and :attr:`done` trials."""
        seconds = time.perf_counter() - self.rate_start
        self.display.update(self._trials, completed=self.done)
        self.display.update(
            self._evaluations,
            completed=min(self.total_evaluations, evaluations),
            info=speed_text(evaluations - self.evaluations0, seconds, best),
        )

    def show_store(self, store: Store, force: bool = False) -> None:
        """Draw what ``store`` holds now (at most every :data:`REFRESH_SECONDS` unless forced)."""
        now = time.perf_counter()
        if not force and now - self._last_read < REFRESH_SECONDS:
            return
        self._last_read = now
        snapshot = store.progress()
        bests = [b for _, b in snapshot.values() if b is not None]
        self.show(sum(n for n, _ in snapshot.values()), max(bests) if bests else math.nan)

    def outcome(self, store: Store, interrupted: bool) -> RunOutcome:
        """The run's outcome, as ``store`` holds it now."""
        done = sum(1 for t in store.trials() if t.status == "done")
        evaluations = sum(n for n, _ in store.progress().values())
        return RunOutcome(
            run_dir=self.run_dir,
            done=done,
            total=self.total,
            interrupted=interrupted,
            wall_seconds=time.perf_counter() - self.start,
            evaluations=evaluations - self.evaluations0,
        )
