"""The sprint: how fast each search method finishes 100 m, beside the GA and the controllers.

Usage::

    python benchmarks/sprint.py [--seeds 1,2,3] [--methods beam,portfolio,archive,horizon,polish]
                                [--minutes 10] [--polish-from benchmarks/runs/best-run.json]
                                [--polish-minutes 30] [--ga-evaluations 2000] [--no-ga]
                                [--json] [--quick]

For every seed and search method, one ``totter.search`` run with the wall-clock budget
``--minutes``, as ``totter sprint`` runs it: ``beam`` (the default method) and ``portfolio``
are anytime (after their first finish they polish it until the budget is spent), so their
rows give both the first finish and the best one at the end, with the number of
improvements. The issue's floors: seed 1 at or below 47.0 game s in 10 minutes on a 2-core
machine, seeds 2 and 3 at or below 48 s. A ``polish`` row polishes ``--polish-from``
(default: the best run known) for ``--polish-minutes``: its first finish is the run it was
given. Every row gives the wall time and the engine updates played.

Beside them, with the same seeds: the paper's GA (Bitmask, steady-state, Seeding) with the
``finish-time`` fitness and a 100 game-second limit, and the linear feedback controller with
CMA-ES, each with ``--ga-evaluations`` evaluations. Every finish time is also given as a ratio
to the human world record (45.53 s, HTML5 QWOP): below 1.0 beats it. ``--json`` ends stdout
with one JSON line of every row; ``--quick`` is a smoke test (tiny budgets: its figures mean
nothing). A short ``--minutes 1 --polish-minutes 1`` tries the whole table quickly.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from dataclasses import asdict, dataclass
from pathlib import Path

from totter.units import HUMAN_RECORD_SECONDS

#: The run a ``polish`` row starts from by default.
BEST_RUN = Path(__file__).resolve().parent / "runs" / "best-run.json"
#: The GA arms: name -> (representation, algorithm).
GA_ARMS: dict[str, tuple[str, str]] = {
    "paper GA (finish-time)": ("bitmask", "steady-state"),
    "controller CMA-ES (finish-time)": ("controller", "cma-es"),
}


@dataclass
class Row:
    """One method on one seed."""

    method: str
    seed: int
    finished: bool
    finish_seconds: float | None
    distance: float
    wall_seconds: float
    engine_updates: int | None
    #: The first finish (game s): a search's first improvement, a polish's given run.
    first_finish_seconds: float | None = None
    #: Faster runs found after the first finish (None for the GA arms).
    improvements: int | None = None

    @property
    def record_ratio(self) -> float | None:
        """Finish time over the human record (below 1 beats it)."""
        if self.finish_seconds is None:
            return None
        return self.finish_seconds / HUMAN_RECORD_SECONDS


def search_row(
    method: str, seed: int, minutes: float, quick: bool, start_run: tuple[int, ...] = ()
) -> Row:
    """One search run in a fresh directory (a polish of ``start_run`` for ``polish``)."""
    from totter.search import SearchConfig, run_search

    config = SearchConfig(
        method=method,
        seed=seed,
        minutes=minutes,
        max_engine_updates=20_000 if quick else None,
        start_run=start_run if method == "polish" else (),
    )
    with tempfile.TemporaryDirectory() as d:
        start = time.perf_counter()
        result = run_search(config, Path(d) / "run")
        wall = time.perf_counter() - start
    run, found = result.run, result.improvements
    if result.given is not None:
        first, later = result.given.finish_seconds, len(found)
    else:
        first = found[0]["finish_seconds"] if found else None
        later = max(len(found) - 1, 0)
    return Row(
        method,
        seed,
        run.finished,
        run.finish_seconds,
        run.distance,
        wall,
        result.engine_updates,
        first,
        later,
    )


def polish_start(path: Path) -> tuple[int, ...]:
    """The keys of the finished run file ``path`` (every update to its finish).

    Raises:
        ValueError: If it is not a run, or it does not finish on this engine.
    """
    from totter.gaits import load_gait
    from totter.search import Run

    gait = load_gait(path)
    if gait.loop:
        raise ValueError(f"{path} is a looping gait, not a run")
    run = Run.played(gait.schedule.masks, gait.pre_click_updates)
    if not run.finished:
        raise ValueError(f"{path} does not finish on this engine")
    return tuple(int(m) for m in run.keys)


def ga_row(name: str, seed: int, evaluations: int, quick: bool) -> Row:
    """One GA trial with the finish-time fitness and a 100 game-second limit."""
    from totter.evaluation.engine import reset_shared_prefix_cache
    from totter.experiments.config import TrialConfig
    from totter.experiments.runner import run_trial

    representation, algorithm = GA_ARMS[name]
    cfg = TrialConfig(
        representation=representation,
        algorithm=algorithm,
        fitness="finish-time",
        time_limit_seconds=100.0,
        evaluations=evaluations,
        pool=30 if quick else 500,
        seed=seed,
    )
    # Each trial starts from an empty process-wide prefix cache, as a fresh run does.
    reset_shared_prefix_cache()
    start = time.perf_counter()
    result = run_trial(cfg)
    wall = time.perf_counter() - start
    finished = result.best_status == "finished"
    return Row(
        name,
        seed,
        finished,
        result.best_game_seconds if finished else None,
        result.best_distance,
        wall,
        None,
    )


def _brief(r: Row) -> str:
    what = f"{r.finish_seconds:.2f} game s" if r.finish_seconds is not None else "no finish"
    if r.first_finish_seconds is not None:
        what += f" (first {r.first_finish_seconds:.2f} s, {r.improvements} faster since)"
    return f"{r.method} seed {r.seed}: {what}, {r.distance:.1f} m, {r.wall_seconds:.0f} s wall"


def print_table(rows: list[Row]) -> None:
    """The rows as a table, then the best finish of each method."""
    head = f"{'method':34} {'seed':>4} {'finish (game s)':>16} {'x record':>9} "
    head += f"{'first finish':>12} {'better':>6} {'distance m':>10} {'wall s':>8} "
    head += f"{'engine updates':>15}"
    print(head)
    for r in rows:
        finish = f"{r.finish_seconds:.2f}" if r.finish_seconds is not None else "not finished"
        ratio = f"{r.record_ratio:.3f}" if r.record_ratio is not None else "-"
        first = f"{r.first_finish_seconds:.2f}" if r.first_finish_seconds is not None else "-"
        better = f"{r.improvements}" if r.improvements is not None else "-"
        updates = f"{r.engine_updates:,}" if r.engine_updates is not None else "-"
        print(
            f"{r.method:34} {r.seed:>4} {finish:>16} {ratio:>9} {first:>12} {better:>6} "
            f"{r.distance:>10.1f} {r.wall_seconds:>8.1f} {updates:>15}"
        )
    print(f"human world record: {HUMAN_RECORD_SECONDS} s (ratio 1.000)")
    for method in dict.fromkeys(r.method for r in rows):
        done = [r.finish_seconds for r in rows if r.method == method and r.finished]
        seeds = len([r for r in rows if r.method == method])
        best = f"best {min(done):.2f} s" if done else "no finish"
        print(f"{method}: finished on {len(done)}/{seeds} seeds; {best}")


def main(argv: list[str] | None = None) -> int:
    """Runs the comparison and prints it."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", default="1,2,3", help="comma-separated seeds")
    ap.add_argument(
        "--methods", default="beam,portfolio,archive,horizon,polish", help="search methods"
    )
    ap.add_argument("--minutes", type=float, default=10.0, help="wall budget per search")
    ap.add_argument(
        "--polish-from", type=Path, default=BEST_RUN, help="the finished run a polish starts from"
    )
    ap.add_argument("--polish-minutes", type=float, default=30.0, help="wall budget of a polish")
    ap.add_argument("--ga-evaluations", type=int, default=2000, help="budget of a GA trial")
    ap.add_argument("--no-ga", action="store_true", help="skip the GA and controller arms")
    ap.add_argument("--json", action="store_true", help="end with one JSON line")
    ap.add_argument("--quick", action="store_true", help="tiny budgets (a smoke test)")
    args = ap.parse_args(argv)
    try:
        seeds = [int(s) for s in args.seeds.split(",") if s.strip()]
    except ValueError:
        ap.error(f"--seeds must be comma-separated integers, got {args.seeds!r}")
    methods = [m.strip() for m in args.methods.split(",") if m.strip()]
    from totter.search import METHODS

    unknown = sorted(set(methods) - set(METHODS))
    if unknown or not methods or not seeds:
        ap.error(f"--methods must name some of {sorted(METHODS)}; --seeds must not be empty")
    for name in ("minutes", "polish_minutes"):
        if not 0 < getattr(args, name) <= 24 * 60:
            ap.error(f"--{name.replace('_', '-')} must be in (0, 1440]")
    start_run: tuple[int, ...] = ()
    if "polish" in methods:
        try:
            start_run = polish_start(args.polish_from)
        except (OSError, ValueError) as exc:
            ap.error(f"--polish-from: {exc}")
    rows: list[Row] = []
    for seed in seeds:
        for method in methods:
            minutes = args.polish_minutes if method == "polish" else args.minutes
            rows.append(search_row(method, seed, minutes, args.quick, start_run))
            print(f"  done: {_brief(rows[-1])}", flush=True)
        if not args.no_ga:
            evaluations = 60 if args.quick else args.ga_evaluations
            for name in GA_ARMS:
                rows.append(ga_row(name, seed, evaluations, args.quick))
                print(f"  done: {_brief(rows[-1])}", flush=True)
    print_table(rows)
    if args.json:
        out = [dict(asdict(r), record_ratio=r.record_ratio) for r in rows]
        print(json.dumps({"human_record_seconds": HUMAN_RECORD_SECONDS, "rows": out}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
