"""``totter sprint``: search the exact game for a run that finishes 100 m fast.

The options are :class:`totter.search.SearchConfig`'s fields; the method's own settings
(:class:`~totter.search.BeamConfig` and the others) are given as ``--param NAME=VALUE``.
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.markup import escape

from totter.cli.common import ForceOption, ProgressOption, ThreadsOption, print_json, renamed
from totter.cli.errors import check_writable_dir, err
from totter.search.config import DEFAULT_METHOD, SearchConfig, SearchConfigError
from totter.search.inputs import parse_params, search_starts
from totter.search.registry import METHODS
from totter.search.runner import check_run_dir_outputs
from totter.signals import Terminated, exit_code
from totter.units import UPDATES_PER_SECOND

#: Game seconds after which a run that has not finished is given up (``--seconds``):
#: the search config's own default.
DEFAULT_MAX_SECONDS: float = SearchConfig.max_game_seconds


def _progress_line(search: Any, engine_updates: int, wall: float) -> str:
    metres, seconds = search.progress()
    best = search.best
    finish = f"{best.finish_seconds:.2f} s" if best is not None and best.finished else "none yet"
    rate = engine_updates / max(wall, 1e-9)
    return (
        f"{metres:6.1f} m at {seconds:5.1f} game s   best finish {finish}   "
        f"{rate / 1000:,.0f}k updates/s"
    )


def sprint(
    run_dir: Annotated[
        Path, typer.Option("--dir", help="Run directory: checkpoints and the run file go here.")
    ],
    method: Annotated[
        str,
        typer.Option(
            help=f"Search method: {', '.join(METHODS)} (default: {DEFAULT_METHOD}, the fastest)."
        ),
    ] = DEFAULT_METHOD,
    seed: Annotated[int, typer.Option(help="Seed of the search's random generator.")] = 1,
    minutes: Annotated[
        float, typer.Option(help="Wall-clock budget in minutes (summed over resumes).")
    ] = 10.0,
    updates: Annotated[
        int | None,
        typer.Option(help="Engine-update budget: stops at the same point on any machine."),
    ] = None,
    segment: Annotated[int, typer.Option(help="Updates each key choice is held.")] = 5,
    max_seconds: Annotated[
        float | None,
        typer.Option(
            "--seconds",
            help="Time limit in game seconds: give up on runs not finished by then.",
            show_default=f"{DEFAULT_MAX_SECONDS:g}",
        ),
    ] = None,
    old_max_seconds: Annotated[float | None, typer.Option("--max-seconds", hidden=True)] = None,
    param: Annotated[
        list[str] | None,
        typer.Option(help="A method setting, NAME=VALUE (repeatable); see docs/search.md."),
    ] = None,
    start_from: Annotated[
        Path | None,
        typer.Option(
            help="Start from this gait or run file's first --start-seconds; with "
            "--method polish, the finished run to polish."
        ),
    ] = None,
    start_seconds: Annotated[
        float | None,
        typer.Option(help="Game seconds of --start-from played before the search (default: 5)."),
    ] = None,
    first: Annotated[
        bool,
        typer.Option(
            "--first",
            help="Stop at the first finish (beam, portfolio) instead of polishing it until "
            "the budget is spent.",
        ),
    ] = False,
    pre_click: Annotated[
        int,
        typer.Option(
            "--pre-click",
            help="Updates the game runs before its first click (a person's game has some; "
            "0: clicked at once, as the exact browser play).",
        ),
    ] = 0,
    threads: ThreadsOption = None,
    scheduler: Annotated[
        str | None,
        typer.Option(
            help="Spread the work over Dask: tcp://HOST:8786, or 'local' for a local "
            "cluster of --workers processes. Same run as without."
        ),
    ] = None,
    workers: Annotated[
        int | None,
        typer.Option(help="With --scheduler local: the local Dask cluster's worker processes."),
    ] = None,
    checkpoint_seconds: Annotated[
        float, typer.Option(help="Wall seconds between checkpoints (they never change the run).")
    ] = 5.0,
    progress: ProgressOption = True,
    json_out: Annotated[
        bool, typer.Option("--json", help="End the output with one JSON line.")
    ] = False,
    force: ForceOption = False,
) -> None:
    """Search the exact game for the fastest run to the finish line.

    Anytime: the search uses its whole budget. After its first finish it
    searches again, wider (a beam's then_widths, default 192 games; then_race,
    default 4, such beams race for their first race_seconds, default 8, and the
    one in front goes on), then polishes the best run (moved key changes,
    dropped or re-keyed segments, stretches re-searched from the run's exact
    states), keeps a change only when the whole run replayed from spawn
    finishes sooner, and writes each faster run to DIR/run.json as it finds it;
    the JSON line lists the improvements. --first stops at the first finish
    instead.

    --method polish --start-from RUN polishes a finished run file of this game version;
    DIR/run.json is written only if a faster run is found, and RUN is left as it is.

    Resumes when DIR holds a checkpoint of the same settings (after Ctrl-C, SIGTERM or
    kill -9) and ends with the same run as an uninterrupted search. Replay a run with
    `totter replay DIR/run.json`, or race it against another with --ghost.

    DIR/run.json is the search's own only beside its checkpoint: a run file put in DIR
    by hand (or left by another search) is never replaced without --force, and a
    --start-from that is DIR/run.json (through any link) is refused.
    """
    max_seconds = renamed("--seconds", max_seconds, "--max-seconds", old_max_seconds)
    if max_seconds is None:
        max_seconds = DEFAULT_MAX_SECONDS
    check_run_dir_outputs(run_dir, [("--start-from", start_from)], force=force)
    start_keys, start_run = search_starts(method, start_from, start_seconds, pre_click)
    config = SearchConfig(
        method=method,
        seed=seed,
        segment=segment,
        max_game_seconds=max_seconds,
        minutes=minutes,
        max_engine_updates=updates,
        threads=threads,
        params=parse_params(method, param or []),
        start_keys=start_keys,
        pre_click_updates=pre_click,
        start_run=start_run,
        first=first,
    )
    if not (math.isfinite(checkpoint_seconds) and 0 <= checkpoint_seconds <= 86_400):
        raise SearchConfigError(
            f"--checkpoint-seconds must be in 0..86400, got {checkpoint_seconds}"
        )
    if workers is not None and (workers < 1 or workers > 1024):
        raise SearchConfigError(f"workers must be in 1..1024, got {workers}")
    if run_dir.exists() and not run_dir.is_dir():
        raise SearchConfigError(f"--dir {run_dir} exists and is not a directory")
    check_writable_dir("--dir", run_dir)
    try:
        result = _run(config, run_dir, scheduler, workers, progress, checkpoint_seconds, force)
    except KeyboardInterrupt as exc:
        saved = "the last checkpoint stands" if getattr(exc, "torn", False) else "checkpoint saved"
        err.print(f"[yellow]interrupted[/yellow]: {saved}; the same command resumes it")
        raise typer.Exit(exit_code(isinstance(exc, Terminated))) from None
    err.print(escape(_summary(result, start_from)))
    if json_out:
        print_json(result.to_dict())


def _summary(result: Any, start_from: Path | None) -> str:
    """The closing line: the run, how the search ended, what was written."""
    run, given = result.run, result.given
    why = "search complete" if result.complete else "budget spent"
    spent = (
        f"{why} after {result.steps} steps, {result.engine_updates:,} engine updates, "
        f"{result.wall_seconds:.0f} s"
    )
    if given is not None and result.out is None:
        return (
            f"no run faster than {start_from} ({given.finish_seconds:.2f} game s) found; "
            f"{spent}; {start_from} is untouched and nothing was written"
        )
    if run.finished:
        head = f"finished 100 m in {run.finish_seconds:.2f} game s ({run.updates} updates)"
        if given is not None:
            head += f", {given.finish_seconds - run.finish_seconds:.2f} s faster than {start_from}"
        elif len(result.improvements) > 1:
            head += f" after {len(result.improvements)} improvements"
    else:
        seconds = run.updates / UPDATES_PER_SECOND
        head = f"not finished: {run.distance:.1f} m after {seconds:.1f} game s"
    wrote = f"wrote {result.out}" if result.out is not None else "no run to write yet"
    return f"{head}; {spent}; {wrote}"


def _run(
    config: SearchConfig,
    run_dir: Path,
    scheduler: str | None,
    workers: int | None,
    progress: bool,
    checkpoint_seconds: float,
    force: bool,
) -> Any:
    from totter.experiments.progress import make_progress
    from totter.search.runner import run_search

    prog = make_progress(err, enabled=progress, label="sprint", counts=False, transient=True)
    budget = config.minutes * 60.0
    task = prog.add_task("sprint", total=budget if math.isfinite(budget) else None, info="")
    last = [0.0]

    def on_step(search: Any, engine_updates: int, wall: float) -> None:
        now = time.monotonic()
        if now - last[0] >= 0.25 or search.done:
            last[0] = now
            prog.update(
                task, completed=min(wall, budget), info=_progress_line(search, engine_updates, wall)
            )

    with prog:
        if scheduler is None:
            return run_search(
                config,
                run_dir,
                on_step=on_step,
                checkpoint_seconds=checkpoint_seconds,
                force=force,
            )
        from totter.distributed.cluster import check_address, dask_client
        from totter.distributed.search_engine import DaskEngine

        if scheduler != "local":
            scheduler = check_address(scheduler)
        with dask_client(scheduler, workers) as client:
            return run_search(
                config,
                run_dir,
                engine=DaskEngine(client),
                on_step=on_step,
                checkpoint_seconds=checkpoint_seconds,
                force=force,
            )
