"""``totter experiment run / resume / list``: studies of named arms and trials."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Annotated, Any

import typer

from totter.cli.common import (
    MAX_POOL_SCALE,
    MAX_TRIALS_AT_ONCE,
    MAX_WORKERS,
    JsonOption,
    ProgressOption,
    SchedulerOption,
    TrialsAtOnceOption,
    WorkersOption,
    print_json,
)
from totter.cli.errors import (
    UserError,
    check_number,
    check_writable_dir,
    err,
    plain,
)
from totter.experiments.config import (
    TrialConfig,
)
from totter.signals import terminate_as_interrupt


def experiment_run(
    study: Annotated[str, typer.Argument(help="A preset name (see `list`) or a study TOML.")],
    run_dir: Annotated[
        Path | None,
        typer.Option("--dir", help="Run directory (default: runs/STUDY-TIMESTAMP)."),
    ] = None,
    trials: Annotated[int | None, typer.Option(help="Trials per arm (override).")] = None,
    evaluations: Annotated[
        int | None, typer.Option(help="Budget per trial (override; for quick runs).")
    ] = None,
    pool_scale: Annotated[
        float | None,
        typer.Option(help="Multiply every seeding pool M by this (for quick runs)."),
    ] = None,
    experiments: Annotated[
        str | None, typer.Option(help="Comma-separated experiment keys to run (e.g. 1,3).")
    ] = None,
    seed: Annotated[int | None, typer.Option(help="Study seed (override).")] = None,
    workers: WorkersOption = None,
    trials_at_once: TrialsAtOnceOption = None,
    scheduler: SchedulerOption = None,
    progress: ProgressOption = True,
    json_out: JsonOption = False,
) -> None:
    """Run every experiment of a study; arms shared between experiments run once.

    Trials run in parallel worker processes; each trial's seed comes from the study seed,
    so the results do not depend on the number of workers. Every evaluation is stored in
    DIR/results.sqlite as it happens: Ctrl-C (or a crash, or kill -9) loses at most the
    evaluations in flight, and `totter experiment resume DIR` finishes the run exactly as
    an uninterrupted run would have.
    """
    from totter.experiments.config import load_study
    from totter.experiments.local import create_run

    check_number("--pool-scale", pool_scale, low=0, low_open=True, high=MAX_POOL_SCALE)
    check_number("--workers", workers, low=1, high=MAX_WORKERS)
    check_number("--trials-at-once", trials_at_once, low=1, high=MAX_TRIALS_AT_ONCE)
    keys = None
    if experiments is not None:
        keys = [k.strip() for k in experiments.split(",") if k.strip()]
        if not keys:
            raise UserError(
                f"--experiments {experiments!r} names no experiment (give keys, e.g. 1,3)"
            )
    st = load_study(study)
    st = st.with_overrides(
        trials=trials,
        evaluations=evaluations,
        pool_scale=pool_scale,
        seed=seed,
        experiments=keys,
    )
    if scheduler is not None and scheduler != "local":
        from totter.distributed import check_address

        scheduler = check_address(scheduler)  # a bad address fails before the run exists
    if run_dir is None:
        run_dir = Path("runs") / f"{st.name}-{time.strftime('%Y%m%d-%H%M%S')}"
    check_writable_dir("--dir", run_dir)
    _check_store_is_no_input(study, run_dir)
    _check_memory(st, workers, scheduler)
    create_run(st, run_dir)
    n_trials = len(st.trial_configs())
    err.print(
        f"study [bold]{plain(st.name)}[/bold]: {len(st.experiments)} experiments, "
        f"{len(st.used_arms())} distinct arms x {st.trials} trials = {n_trials} trials "
        f"-> {plain(run_dir)}"
    )
    _execute(run_dir, workers, progress, json_out, scheduler, trials_at_once=trials_at_once)


def _check_store_is_no_input(study: str, run_dir: Path) -> None:
    """The rule for outputs: the store is not the study file.

    A store is never replaced: ``create_run`` refuses a directory that holds one.
    """
    from totter.experiments.store import STORE_NAME
    from totter.outputs import Output, check_outputs

    if Path(study).is_file():
        check_outputs([Output("--dir", run_dir / STORE_NAME, own=True)], [("study", study)])


def _check_memory(st: object, workers: int | None, scheduler: str | None) -> None:
    """A study whose trials running at once are estimated over the bound is refused."""
    from totter.experiments.local import default_workers
    from totter.experiments.memory import check_trial_memory

    # Locally every worker runs a trial at a time; on Dask each machine runs its own.
    at_once = 1 if scheduler not in (None, "local") else (workers or default_workers())
    configs = [cfg for _, _, cfg in st.trial_configs()]  # type: ignore[attr-defined]
    check_trial_memory(configs, at_once, lower="--evaluations, --pool-scale or --workers")


def _execute(
    run_dir: Path,
    workers: int | None,
    progress: bool,
    json_out: bool,
    scheduler: str | None,
    checked: bool = False,
    trials_at_once: int | None = None,
) -> None:
    from totter.experiments.local import execute_run

    with terminate_as_interrupt() as caught:
        if scheduler is None:
            at_once = {} if trials_at_once is None else {"trials_at_once": trials_at_once}
            outcome = execute_run(
                run_dir,
                workers=workers,
                progress=progress,
                console=err,
                check_integrity=not checked,
                **at_once,
            )
        else:
            from totter.distributed import DaskNotInstalledError
            from totter.distributed.executor import DaskRunError, execute_run_dask

            try:
                outcome = execute_run_dask(
                    run_dir, scheduler=scheduler, workers=workers, progress=progress, console=err
                )
            except (DaskNotInstalledError, DaskRunError) as exc:
                raise UserError(str(exc)) from None
    rate = outcome.evaluations / max(outcome.wall_seconds, 1e-9)
    if outcome.interrupted:
        err.print(
            f"[yellow]interrupted[/yellow]: {outcome.done}/{outcome.total} trials done; "
            f"finish with: totter experiment resume {plain(run_dir)}"
        )
    else:
        err.print(
            f"done: {outcome.done}/{outcome.total} trials, {outcome.evaluations} evaluations "
            f"in {outcome.wall_seconds:.1f} s ({rate:,.0f}/s); report: totter report "
            f"{plain(run_dir)}"
        )
    if json_out:
        print_json(
            {
                "run_dir": str(run_dir),
                "done": outcome.done,
                "total": outcome.total,
                "interrupted": outcome.interrupted,
                "wall_seconds": round(outcome.wall_seconds, 3),
                "evaluations": outcome.evaluations,
                "evaluations_per_second": round(rate, 1),
            }
        )
    if outcome.interrupted:
        raise typer.Exit(caught.exit_code)


def experiment_resume(
    run_dir: Annotated[Path, typer.Argument(help="The run directory to finish.")],
    workers: WorkersOption = None,
    trials_at_once: TrialsAtOnceOption = None,
    scheduler: SchedulerOption = None,
    progress: ProgressOption = True,
    json_out: JsonOption = False,
) -> None:
    """Finish an interrupted run: replay stored evaluations, compute only the missing ones.

    The result is the store an uninterrupted run would have produced. A store from a newer
    Totter or from another game version is refused.
    """
    from totter.experiments.store import Store
    from totter.game import GAME_VERSION

    check_number("--workers", workers, low=1, high=MAX_WORKERS)
    check_number("--trials-at-once", trials_at_once, low=1, high=MAX_TRIALS_AT_ONCE)
    with Store.open(run_dir, game_version=GAME_VERSION, check_integrity=True) as store:
        trials = store.trials()
    left = sum(1 for t in trials if t.status != "done")
    err.print(f"{plain(run_dir)}: {len(trials) - left}/{len(trials)} trials done, {left} to finish")
    _execute(
        run_dir, workers, progress, json_out, scheduler, checked=True, trials_at_once=trials_at_once
    )


def experiment_list(
    study: Annotated[str | None, typer.Argument(help="Show this preset or TOML in detail.")] = None,
    json_out: JsonOption = False,
) -> None:
    """List the shipped study presets, or the experiments and arms of one study.

    The tables are human text, on stderr as every command's; --json ends stdout with one
    JSON line of the same.
    """
    from rich.table import Table

    from totter.experiments.config import load_study, preset_names

    if study is None:
        table = Table(title="Study presets")
        for col in ("name", "experiments", "distinct arms", "trials per arm", "title"):
            table.add_column(col)
        presets = []
        for name in preset_names():
            st = load_study(name)
            table.add_row(
                plain(name),
                str(len(st.experiments)),
                str(len(st.used_arms())),
                str(st.trials),
                plain(st.title),
            )
            presets.append(
                {
                    "name": name,
                    "experiments": len(st.experiments),
                    "arms": len(st.used_arms()),
                    "trials": st.trials,
                    "title": st.title,
                }
            )
        err.print(table)
        if json_out:
            print_json({"presets": presets})
        return
    st = load_study(study)
    base = TrialConfig().to_dict()
    err.print(
        f"[bold]{plain(st.name)}[/bold]: {plain(st.title)} "
        f"({st.trials} trials per arm, seed {st.seed})"
    )
    listed: dict[str, dict[str, dict[str, Any]]] = {}
    for exp in st.experiments:
        table = Table(title=plain(f"Experiment {exp.key}: {exp.title} {exp.note}".strip()))
        table.add_column("label")
        table.add_column("arm")
        table.add_column("settings (beyond the defaults)")
        for label, arm in exp.arms.items():
            cfg = st.arms[arm]
            diff = {
                k: v
                for k, v in cfg.to_dict().items()
                if k != "seed" and (k not in base or base[k] != v)
            }
            settings = ", ".join(f"{k}={v}" for k, v in diff.items()) or "-"
            table.add_row(plain(label), plain(arm), plain(settings))
            listed.setdefault(exp.key, {})[label] = {"arm": arm, "settings": diff}
        err.print(table)
    if json_out:
        print_json(
            {
                "name": st.name,
                "title": st.title,
                "trials": st.trials,
                "seed": st.seed,
                "experiments": listed,
            }
        )
