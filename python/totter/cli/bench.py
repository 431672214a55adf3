"""``totter bench``: evaluations per second, the engine alone and a GA trial."""

from __future__ import annotations

from typing import Annotated

import typer

from totter.cli.common import (
    MAX_BENCH_GAITS,
    JsonOption,
    print_json,
)
from totter.cli.errors import (
    check_number,
    err,
)
from totter.experiments.bench import run_bench


def _check_memory(gaits: int, evaluations: int) -> None:
    """The gaits (one batch) and the trial, estimated as a trial's pool and budget are."""
    from totter.experiments.config import TrialConfig
    from totter.experiments.memory import check_trial_memory

    as_trial = TrialConfig(
        init="seeded", pool=max(gaits, 25), seeding_seconds=45.0, evaluations=evaluations
    )
    check_trial_memory([as_trial], lower="--gaits or --evaluations")


def bench(
    gaits: Annotated[int, typer.Option(help="Random Bitmask gaits for the engine alone.")] = 2000,
    evaluations: Annotated[
        int, typer.Option(help="Budget of the GA trial (steady-state, random init).")
    ] = 1000,
    seed: Annotated[int, typer.Option(help="Seed of the random gaits and the trial.")] = 0,
    json_out: JsonOption = False,
) -> None:
    """Measure evaluations per second: the engine alone, and a GA trial on top of it.

    The engine runs random Bitmask gaits (45 s limit) in one batched call, on one thread
    and on all threads; the GA runs a steady-state Bitmask trial (random initialisation,
    one engine thread) through the experiments layer. The ratio shows the GA's overhead.

    Every pass is fresh work: the engine passes use no prefix cache, and the trial starts
    with an empty one (as any run does), whose hits are printed beside its rate.
    """
    from totter.experiments.config import MAX_EVALUATIONS, MAX_SEED

    check_number("--gaits", gaits, low=1, high=MAX_BENCH_GAITS)
    check_number("--evaluations", evaluations, low=2, high=MAX_EVALUATIONS)
    check_number("--seed", seed, low=0, high=MAX_SEED)
    _check_memory(gaits, evaluations)
    figures = run_bench(gaits, evaluations, seed)
    for line in figures["lines"]:
        err.print(line)
    if json_out:
        print_json({k: v for k, v in figures.items() if k != "lines"})
