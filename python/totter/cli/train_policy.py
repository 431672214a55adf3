"""``totter train-policy``: train a closed-loop policy (rhythm: CMA-ES; dagger: from the search).

The options are :class:`totter.policy.training.TrainConfig`'s main fields; the stages are
described there and in docs/envs.md.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Annotated, Any

import typer

from totter.cli.common import JsonOption, ProgressOption, ThreadsOption, print_json
from totter.cli.errors import UserError, check_writable_dir, err
from totter.signals import terminate_as_interrupt


def _hidden(text: str) -> tuple[int, ...]:
    try:
        sizes = tuple(int(v) for v in text.split(",") if v.strip())
    except ValueError:
        raise UserError(f"--hidden {text!r}: give layer sizes like 64,64") from None
    if not sizes or min(sizes) < 1 or max(sizes) > 4096:
        raise UserError(f"--hidden {text!r}: give 1 or more layer sizes in 1..4096")
    return sizes


def train_policy(
    out: Annotated[Path, typer.Option(help="The policy file to write (after every round).")],
    minutes: Annotated[
        float,
        typer.Option(
            help="Budget: minutes of engine work on two cores of the reference machine "
            "(an engine-update count, so training stops at the same point on any machine)."
        ),
    ] = 60.0,
    seed: Annotated[
        int, typer.Option(min=0, help="Seed of every random choice of the training.")
    ] = 1,
    recipe: Annotated[
        str,
        typer.Option(
            help="rhythm (a linear clock-driven policy evolved by CMA-ES on perturbed "
            "starts: the one that finishes) or dagger (an MLP: imitation of the search, "
            "DAgger with the search as expert, then ES).",
        ),
    ] = "rhythm",
    hidden: Annotated[
        str, typer.Option(help="dagger: hidden layer sizes, comma-separated.")
    ] = "64,64",
    expert_runs: Annotated[
        int,
        typer.Option(
            min=0,
            max=1000,
            help="dagger: perturbed starts the imitation stage searches a run from.",
        ),
    ] = 10,
    expert: Annotated[
        str,
        typer.Option(
            help="dagger: the teacher, beam (a short beam from each state) or rollout (a "
            "one-step search with the policy's own rollouts; cheaper).",
        ),
    ] = "beam",
    from_run: Annotated[
        list[Path] | None,
        typer.Option(
            help="dagger: a finished run file (sprint's) to imitate as well (repeatable).",
        ),
    ] = None,
    run_dir: Annotated[
        Path | None,
        typer.Option(
            "--dir",
            help="Training directory: its checkpoint (resumed when there, with the same "
            "settings) (default: OUT with .training in place of .json).",
        ),
    ] = None,
    threads: ThreadsOption = None,
    progress: ProgressOption = True,
    json_out: JsonOption = False,
) -> None:
    """Train a closed-loop policy that reads the runner's state and the clock.

    --recipe rhythm (default): random window gaits of several clock periods (each key held
    over one window of the cycle) on perturbed starts (late first click, late keys), the
    best evolved by CMA-ES into the fastest such rhythm, then, as a linear policy of the
    runner's state and the clock, on fresh perturbed starts towards running faster.

    --recipe dagger: an MLP imitates the search's exact runs, learns with DAgger with the
    search as expert, then is fine-tuned by evolution strategies in the engine.

    The policy is judged on perturbed starts (python benchmarks/policies.py --policy OUT);
    play it with totter replay.
    """
    from totter.experiments.progress import make_progress
    from totter.policy.training import RECIPES, TrainConfig, Trainer

    sizes = _hidden(hidden)
    directory = run_dir if run_dir is not None else out.with_suffix(".training")
    check_writable_dir("--dir", directory)
    check_writable_dir("--out", out.parent)
    runs = tuple(str(p) for p in from_run or ())
    for p in from_run or ():
        if not p.is_file():
            raise UserError(f"--from-run {p}: no such file")
    if recipe not in RECIPES:
        raise UserError(f"--recipe must be one of {', '.join(RECIPES)}, got {recipe!r}")
    if expert not in ("beam", "rollout"):
        raise UserError(f"--expert must be beam or rollout, got {expert!r}")
    if not 0 < minutes <= 10_000:
        raise UserError(f"--minutes must be in (0, 10000], got {minutes:g}")
    config = TrainConfig(
        minutes=minutes,
        seed=seed,
        recipe=recipe,
        hidden=sizes,
        expert_runs=expert_runs,
        from_runs=runs,
        expert=expert,
        threads=threads,
    )
    trainer = Trainer(config, directory)
    if trainer.resumed:
        err.print(f"resuming the training in {directory} ({trainer.state.stage} stage)")
    started = time.monotonic()
    prog = make_progress(err, enabled=progress, label="train-policy", counts=False)
    task = prog.add_task("train", total=config.budget, info="")
    with terminate_as_interrupt() as caught:
        try:
            with prog:
                trainer.run(on_round=lambda p: _show(prog, task, p), out=out)
        except KeyboardInterrupt:
            err.print(
                f"[yellow]interrupted[/yellow]: the checkpoint of round {trainer.state.round} "
                f"in {directory} stands; the same command resumes it"
            )
            raise typer.Exit(caught.exit_code) from None
    policy = trainer.policy
    assert policy is not None
    trainer.write_policy(out)
    wall = time.monotonic() - started
    err.print(
        f"wrote {out}: {trainer.state.played:,} engine updates, {wall:.0f} s wall this session"
    )
    if json_out:
        print_json(
            {
                "out": str(out),
                "engine_updates": trainer.state.played,
                "wall_seconds": round(wall, 1),
                "recipe": recipe,
                "labels": trainer.progress().data,
                "hidden": list(policy.hidden),
            }
        )


def _show(prog: Any, task: Any, p: Any) -> None:
    """Show a round's progress (a :class:`~totter.policy.training.Progress`)."""
    shown = "  ".join(f"{k} {v:.3g}" for k, v in p.last.items())
    labels = f"{p.data:,} labels  " if p.data else ""  # the dagger recipe's data set
    prog.update(
        task,
        completed=min(p.played, p.budget),
        info=f"{p.stage} round {p.round}  {labels}{shown}",
    )
