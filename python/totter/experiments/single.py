"""One trial in a run directory of its own: ``totter evolve --dir DIR`` and its resume.

The run is an ordinary store (a study named ``evolve`` with one arm and one trial, whose
seed is the trial's own), so every evaluation is stored as it comes, ``totter evolve
--dir DIR`` run again (or ``totter experiment resume DIR``) finishes it after Ctrl-C, a
crash or ``kill -9`` exactly as an uninterrupted run would have, and ``totter report DIR``
reads it. This is how an in-process evaluator kind runs (a browser's: hours of real-time
runs).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

from totter.experiments.config import ConfigError, Experiment, Study, TrialConfig
from totter.experiments.recording import EvaluationCounter
from totter.experiments.store import Store, StoreError, run_lock
from totter.experiments.trial import TrialResult, run_stored_trial

#: The study name and arm of a ``totter evolve`` run.
EVOLVE = "evolve"


def evolve_study(cfg: TrialConfig) -> Study:
    """The one-arm, one-trial study a ``totter evolve`` run stores."""
    return Study(
        name=EVOLVE,
        title=f"totter evolve: {cfg.representation}, {cfg.algorithm}, {cfg.evaluator}",
        trials=1,
        seed=cfg.seed,
        arms={EVOLVE: cfg},
        experiments=[Experiment(key="1", title="totter evolve", arms={cfg.representation: EVOLVE})],
    )


def find_single_run(
    run_dir: str | Path, requested: dict[str, Any]
) -> tuple[int, TrialConfig] | None:
    """The trial of an existing ``totter evolve`` run in ``run_dir``, or None if there is none.

    Args:
        run_dir: The run directory.
        requested: Trial settings the user gave; each must equal the stored one.

    Returns:
        (trial id, stored config), or None when ``run_dir`` holds no store.

    Raises:
        StoreError: If ``run_dir`` holds a study's run, or an unreadable store.
        ConfigError: If a requested setting differs from the stored run's.
    """
    from totter.game import GAME_VERSION

    if not Store.locate(run_dir).exists():
        return None
    with Store.open(run_dir, game_version=GAME_VERSION) as store:
        trials = store.trials()
        name = store.study().get("name")
    if name != EVOLVE or len(trials) != 1:
        raise StoreError(
            f"{run_dir} holds the run of study {name!r}, not of `totter evolve`; "
            f"finish it with `totter experiment resume {run_dir}` or choose another --dir"
        )
    stored = TrialConfig.from_dict(trials[0].config)
    for key, value in requested.items():
        if stored.value_of(key) != value:
            raise ConfigError(
                f"{run_dir} holds a run with {key} = {stored.value_of(key)!r}, not {value!r}: "
                "resume it without that option, or choose another --dir"
            )
    return trials[0].id, stored


def create_single_run(run_dir: str | Path, cfg: TrialConfig) -> int:
    """Create ``run_dir`` with one pending trial of ``cfg`` (its seed as given); its id."""
    from totter.game import GAME_VERSION

    trials = [(EVOLVE, 0, cfg.seed, cfg.to_json())]
    with Store.create(run_dir, GAME_VERSION, evolve_study(cfg).to_dict(), trials) as store:
        return store.trials()[0].id


def stored_evaluations(run_dir: str | Path) -> int:
    """Evaluations (both phases) stored in a run."""
    with Store.open(run_dir) as store:
        return sum(n for n, _ in store.progress().values())


def run_single(
    run_dir: str | Path,
    trial_id: int,
    cfg: TrialConfig,
    *,
    counter: EvaluationCounter | None = None,
    stop: Callable[[], bool] | None = None,
    threads: int | None = None,
    evaluator_hook: Callable[[Any, str], Any] | None = None,
) -> TrialResult:
    """Run (or finish) the stored trial: stored evaluations are replayed, the rest run.

    Raises:
        StoreError: If another process is running this run.
        TrialInterruptedError: When ``stop`` returns True (everything so far is stored).
    """
    with run_lock(run_dir), Store.open(run_dir) as store:
        return run_stored_trial(
            store,
            trial_id,
            cfg,
            stop=stop,
            counter=counter,
            threads=threads,
            evaluator_hook=evaluator_hook,
        )
