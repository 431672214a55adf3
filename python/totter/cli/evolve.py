"""``totter evolve``: one GA trial, stored as it runs and resumed by the same command."""

from __future__ import annotations

import json
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any

import typer

from totter.cli.common import (
    ForceOption,
    ThreadsOption,
    finite,
    print_json,
    renamed,
)
from totter.cli.errors import (
    UserError,
    check_number,
    check_writable_file,
    err,
    plain,
)
from totter.experiments.config import (
    ALGORITHM_NAMES,
    INIT_NAMES,
    REPRESENTATION_NAMES,
    TrialConfig,
)
from totter.signals import StopSignal, terminate_as_interrupt


def _start_genome(path: Path, representation: str) -> str:
    """The genome of a gait or run file as JSON text, if it is of ``representation``."""
    from totter.experiments.recording import genome_json
    from totter.gaits import get_representation, load_gait

    gait = load_gait(path)
    if gait.representation != representation:
        raise UserError(
            f"--start-from: {path} holds a {gait.representation} genome, but the trial's "
            f"representation is {representation} (add --representation {gait.representation})"
        )
    return genome_json(get_representation(representation), gait.genome)


def evolve(
    representation: Annotated[
        str | None,
        typer.Option(help=f"Gait representation: {', '.join(REPRESENTATION_NAMES)}."),
    ] = None,
    algorithm: Annotated[
        str | None, typer.Option(help=f"GA type: {', '.join(ALGORITHM_NAMES)}.")
    ] = None,
    population: Annotated[
        int | None, typer.Option(help="Population size, at least 2 (default: 25).")
    ] = None,
    init: Annotated[
        str | None, typer.Option(help=f"Initialisation: {', '.join(INIT_NAMES)}.")
    ] = None,
    pool: Annotated[int | None, typer.Option(help="Seeding pool size M (default: 500).")] = None,
    evaluations: Annotated[
        int | None, typer.Option(help="Budget in fitness evaluations (default: 1000).")
    ] = None,
    seed: Annotated[int | None, typer.Option(help="The trial's seed (default: 0).")] = None,
    config: Annotated[
        Path | None,
        typer.Option(help="TOML file of trial parameters (flags given override it)."),
    ] = None,
    out_path: Annotated[
        Path, typer.Option("--out", help="The file to write the best gait to (JSON).")
    ] = Path("best-gait.json"),
    threads: ThreadsOption = None,
    time_limit: Annotated[
        float | None,
        typer.Option(
            "--seconds", help="Time limit of an evaluation, in game seconds (default: 45)."
        ),
    ] = None,
    old_time_limit: Annotated[float | None, typer.Option("--time-limit", hidden=True)] = None,
    replacement_k: Annotated[
        int | None,
        typer.Option(
            "--replacement-k",
            help="Steady-state GA: each child replaces one of the K worst, K from 1 to the "
            "population (default: 5, or the population when it is smaller).",
        ),
    ] = None,
    evaluator: Annotated[
        str | None,
        typer.Option(
            help="Who plays the genomes: 'engine' (ours, thousands a second) or 'browser' (a "
            "QWOP page in headless Chromium, in real time as the paper did: SLOW, one run at "
            "a time and up to --seconds of wall time each: 1000 evaluations of 45 s "
            "take up to about 15 hours, seeding more; needs chromium and tesseract-ocr)."
        ),
    ] = None,
    page: Annotated[
        str | None,
        typer.Option(
            help="With --evaluator browser: 'totter' (our play page) or 'qwop' (the real "
            "HTML5 QWOP page, at --url)."
        ),
    ] = None,
    url: Annotated[
        str | None,
        typer.Option(help="With --evaluator browser: the page (default: our own server's)."),
    ] = None,
    exact: Annotated[
        bool | None,
        typer.Option(
            "--exact/--real-time",
            help="With --evaluator browser: play each genome exactly (the page's own loop "
            "under a paused browser clock: every evaluation is the engine's, faster than real "
            "time; the default with --page qwop) or in real time as the paper did (the "
            "default on our own play page, which runs its game on the server; on the real "
            "page it misreads: keys land between updates).",
        ),
    ] = None,
    pages: Annotated[
        int | None,
        typer.Option(
            help="With --evaluator browser: play this many genomes at once, each on a page "
            "of its own (its own browser); the stored evaluations are the same (1).",
        ),
    ] = None,
    run_dir: Annotated[
        Path | None,
        typer.Option(
            "--dir",
            help="Store every evaluation in this run directory as it comes; the same command "
            "again finishes an interrupted run (Ctrl-C, kill -9) (default with --evaluator "
            "browser: runs/evolve-TIMESTAMP).",
        ),
    ] = None,
    start_from: Annotated[
        Path | None,
        typer.Option(
            "--start-from",
            help="Put this gait or run file's genome in the initial population (it must be "
            "of the trial's representation: a run from `totter sprint` is a "
            "bitmask-duration genome).",
        ),
    ] = None,
    json_out: Annotated[
        bool, typer.Option("--json", help="End the output with one JSON line of results.")
    ] = False,
    force: ForceOption = False,
) -> None:
    """Run one GA trial, print the best gait and write it as a gait file.

    Parameters not given come from --config, else from the paper's defaults (steady-state
    Bitmask GA, population 25, Seeding(500, 25), 1000 evaluations of 45 game seconds).
    With --evaluator browser every genome is played on a page in real time, as the paper
    did: slow by nature, so every evaluation is stored (--dir) and the run can be resumed.

    --out never replaces the --config or --start-from file (through any link), nor a
    file that is there already unless --force is given or it is this trial's own gait
    file (written by the same settings: a resume, or the same command again).
    """
    from totter.experiments.progress import rate_text
    from totter.experiments.recording import EvaluationCounter
    from totter.experiments.trial import run_trial

    time_limit = renamed("--seconds", time_limit, "--time-limit", old_time_limit)
    cfg = load_trial(config) if config is not None else TrialConfig()
    changes = {
        k: v
        for k, v in {
            "representation": representation,
            "algorithm": algorithm,
            "population": population,
            "init": init,
            "pool": pool,
            "evaluations": evaluations,
            "seed": seed,
            "time_limit_seconds": time_limit,
            "evaluator": evaluator,
            "page": page,
            "url": url,
            "exact": exact,
        }.items()
        if v is not None
    }
    if "population" in changes and "pool" not in changes and cfg.pool < changes["population"]:
        changes["pool"] = changes["population"]
    options = _replacement_options(cfg, changes.get("population"), replacement_k)
    if options is not None:
        changes["options"] = options
    if start_from is not None:
        wanted = changes.get("representation", cfg.representation)
        changes["start_genomes"] = (_start_genome(start_from, wanted),)
    if exact is None and page == "qwop":  # exact where it is exact
        changes["exact"] = True
    cfg = cfg.replace(**changes)
    from totter.game import MAX_THREADS

    check_number("--threads", threads, low=1, high=MAX_THREADS)
    if pages is not None:
        threads = _pages(cfg, pages)
    check_writable_file("--out", out_path)  # before the work, which it would lose
    outputs = _Outputs(out_path, config, start_from, force)
    counter = EvaluationCounter()
    log: list = []
    start = time.perf_counter()
    total = cfg.evaluations + (cfg.pool if cfg.init == "seeded" else 0)
    if run_dir is not None or cfg.in_process:
        run_dir, cfg, result = _evolve_stored(
            cfg, run_dir, changes, config, counter, threads, outputs
        )
    else:
        outputs.check(cfg, None)
        _check_memory(cfg)
        result = _with_progress(
            lambda stop: run_trial(cfg, counter=counter, threads=threads, log=log, stop=stop),
            counter,
            total=total,
        )
    wall = time.perf_counter() - start
    from totter.gaits import get_representation, save_gait

    rep = get_representation(cfg.representation)
    genome = rep.from_json(json.loads(result.best_genome))
    save_gait(
        out_path,
        cfg.representation,
        genome,
        fitness=finite(result.best_fitness),
        fitness_name=cfg.fitness,
        distance=finite(result.best_distance),
        game_seconds=finite(result.best_game_seconds),
        status=result.best_status,
        max_updates=cfg.max_updates,
        seed=cfg.seed,
        config=cfg.to_dict(),
    )
    n_all = result.evaluations + result.seed_evaluations
    err.print(
        f"best fitness [bold]{result.best_fitness:.2f}[/bold] "
        f"(initial population best {result.initial_best_fitness:.2f}): "
        f"{result.best_distance:.1f} m in {result.best_game_seconds:.1f} game s, "
        f"{result.best_status}; {result.evaluations} evaluations"
        + (f" + {result.seed_evaluations} seeding" if result.seed_evaluations else "")
        + f" in {wall:.1f} s ({rate_text(n_all, wall, '/s', ' s each')})"
    )
    err.print(f"best gait ({cfg.representation}): {plain(_genome_text(genome))}")
    err.print(f"wrote {plain(out_path)}")
    if run_dir is not None:
        err.print(f"every evaluation is in {plain(run_dir)} (totter report {plain(run_dir)})")
    if json_out:
        print_json(
            {
                "best_fitness": finite(result.best_fitness),
                "best_distance": finite(result.best_distance),
                "best_game_seconds": finite(result.best_game_seconds),
                "best_status": result.best_status,
                "initial_best_fitness": finite(result.initial_best_fitness),
                "evaluations": result.evaluations,
                "seed_evaluations": result.seed_evaluations,
                "mean_fitness": finite(result.mean_fitness),
                "representation": cfg.representation,
                "algorithm": cfg.algorithm,
                "init": cfg.init,
                "seed": cfg.seed,
                "out": str(out_path),
                "evaluator": cfg.evaluator,
                "run_dir": None if run_dir is None else str(run_dir),
                "wall_seconds": round(wall, 3),
            }
        )


@dataclass(frozen=True)
class _Outputs:
    """What ``totter evolve`` writes and reads, for the rule for outputs."""

    out: Path
    config: Path | None
    start: Path | None
    force: bool

    def check(self, cfg: TrialConfig, run_dir: Path | None) -> None:
        """Before any work: --out is no input, not the run's store, no stranger's file.

        A gait file at --out written by the same trial (its ``config`` is this trial's,
        as a resume or the same command again writes it) is the command's own.
        """
        from totter.experiments.store import STORE_NAME
        from totter.outputs import Output, check_outputs

        outputs = [Output("--out", self.out, own=_written_by(self.out, cfg))]
        if run_dir is not None:  # the store a resume goes on writing is the command's own
            outputs.append(Output("--dir", run_dir / STORE_NAME, own=True))
        inputs = [("--config", self.config), ("--start-from", self.start)]
        check_outputs(outputs, inputs, force=self.force)


def _check_memory(cfg: TrialConfig) -> None:
    """A trial estimated over the memory bound is refused before it starts."""
    from totter.experiments.memory import check_trial_memory

    check_trial_memory([cfg], lower="--evaluations or --pool (or --init random)")


def _written_by(path: Path, cfg: TrialConfig) -> bool:
    """Whether ``path`` is a gait file that a trial of ``cfg`` wrote."""
    try:
        if not path.is_file() or path.stat().st_size > 16 * 1024**2:
            return False
        stored = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError, RecursionError):
        return False
    return isinstance(stored, dict) and stored.get("config") == cfg.to_dict()


def _replacement_options(
    cfg: TrialConfig, population: int | None, replacement_k: int | None
) -> dict[str, Any] | None:
    """The trial's GA options with its worst-k replacement's k, if it must change.

    ``--replacement-k`` sets k; else a population given smaller than k (5 by default)
    brings k down to it, so that ``--population 3`` runs as it reads. A k the config
    file sets is kept (and checked against the population by the GA).
    """
    check_number("--replacement-k", replacement_k, low=1)
    if replacement_k is not None:
        return {**cfg.options, "replacement_k": replacement_k}
    if population is None or "replacement_k" in cfg.options:
        return None
    if population < cfg.ga.replacement_k:
        return {**cfg.options, "replacement_k": population}
    return None


def _evolve_stored(
    cfg: TrialConfig,
    run_dir: Path | None,
    changes: dict[str, Any],
    config: Path | None,
    counter: Any,
    threads: int | None,
    outputs: _Outputs,
) -> tuple[Path, TrialConfig, Any]:
    """``totter evolve`` with a store: create or resume ``run_dir``, run its trial.

    Returns:
        The run directory, the trial's config (the stored one on a resume), the result.
    """
    from totter.evaluation.base import EvaluatorFailedError
    from totter.evaluation.registry import missing_requirement
    from totter.experiments.single import (
        create_single_run,
        find_single_run,
        run_single,
        stored_evaluations,
    )

    if run_dir is None:
        run_dir = Path("runs") / f"evolve-{time.strftime('%Y%m%d-%H%M%S')}"
    found = find_single_run(run_dir, cfg.to_dict() if config is not None else changes)
    if found is not None:
        cfg = found[1]
    outputs.check(cfg, run_dir)
    _check_memory(cfg)
    if (reason := missing_requirement(cfg.evaluator)) is not None:
        raise UserError(f"the {cfg.evaluator} evaluator cannot run here: {reason}")
    if found is None:
        trial_id = create_single_run(run_dir, cfg)
        err.print(f"storing every evaluation in {run_dir}")
    else:
        trial_id = found[0]
        err.print(f"resuming {run_dir}: {stored_evaluations(run_dir)} evaluations stored")
    describe = getattr(cfg.evaluator_settings, "describe", None)
    if callable(describe):
        err.print(describe(cfg))
    hook = _print_each_run if cfg.in_process else None
    try:
        result = _with_progress(
            lambda stop: run_single(
                run_dir,
                trial_id,
                cfg,
                counter=counter,
                stop=stop,
                threads=threads,
                evaluator_hook=hook,
            ),
            counter,
            total=cfg.evaluations + (cfg.pool if cfg.init == "seeded" else 0),
            resume=f"totter evolve --dir {run_dir}",
        )
    except EvaluatorFailedError as exc:
        raise UserError(
            f"{exc}; the evaluations so far are stored: fix the cause and run "
            f"`totter evolve --dir {run_dir}` to go on"
        ) from None
    return run_dir, cfg, result


def _pages(cfg: TrialConfig, pages: int) -> int:
    """``--pages``: the threads of an evaluator kind that plays pages (its settings say so).

    Raises:
        UserError: For a count out of range, or a kind that plays no pages.
    """
    from totter.evaluation.registry import EVALUATORS

    limits = {k.name: getattr(k.settings_class(), "MAX_PAGES", None) for k in EVALUATORS.values()}
    with_pages = [name for name, limit in limits.items() if limit]
    check_number("--pages", pages, low=1, high=max((limits[n] for n in with_pages), default=1))
    if limits[cfg.evaluator] is None:
        kinds = " or ".join(f"--evaluator {name}" for name in with_pages)
        raise UserError(f"--pages is for {kinds} (the engine uses --threads)")
    check_number("--pages", pages, low=1, high=limits[cfg.evaluator])
    return pages  # such an evaluator's threads are its pages


def _print_each_run(inner: Any, phase: str) -> Any:
    """Print each evaluation as it comes (an in-process kind's run takes seconds)."""

    def show(ev: Any) -> None:
        what = f"{ev.status}, {ev.distance:.1f} m in {ev.game_seconds:.1f} s"
        if ev.error:
            what = f"error: {ev.error}"
        err.print(f"  {phase} evaluation: {what}, fitness {ev.fitness:.2f}")

    inner.on_evaluation = show
    return inner


def load_trial(path: Path) -> TrialConfig:
    """Load a trial TOML (``totter evolve --config``)."""
    from totter.experiments.config import load_trial_config

    return load_trial_config(path)


def _genome_text(genome: list) -> str:
    if genome and isinstance(genome[0], float):  # a controller: real-valued weights
        return f"{len(genome)} real-valued genes (see the gait file)"
    parts = [g if isinstance(g, str) else f"{g[0]}:{g[1]}" for g in genome]
    return " ".join(parts)


def _with_progress(fn: Any, counter: Any, total: int, resume: str | None = None) -> Any:
    """Run ``fn(stop)`` under a Rich progress bar fed by ``counter``; Ctrl-C stops it.

    ``resume`` is the command that finishes the run after an interruption, if any.
    """
    from totter.experiments.progress import make_progress, speed_text
    from totter.experiments.recording import TrialInterruptedError

    # A bar drawn off a terminal only leaves a blank line.
    prog = make_progress(
        err, enabled=err.is_terminal, label="evaluations", elapsed=False, transient=True
    )
    task = prog.add_task("run", total=total, info="")
    start = time.perf_counter()
    last = [0.0]

    def stop() -> bool:
        now = time.perf_counter()
        if now - last[0] > 0.2:
            last[0] = now
            info = speed_text(counter.evaluations, now - start, counter.best)
            prog.update(task, completed=counter.evaluations, info=info)
        return False

    caught = StopSignal()
    try:
        with prog, terminate_as_interrupt() as caught:
            return fn(stop)
    except (KeyboardInterrupt, TrialInterruptedError):
        err.print(
            "[yellow]interrupted[/yellow]" + (f": finish with {plain(resume)}" if resume else "")
        )
        raise typer.Exit(caught.exit_code) from None
