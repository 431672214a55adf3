"""The adapter between the watch pages and an experiment store (``--store RUN_DIR``).

Only this module knows how ``totter.experiments`` stores trials; the app sees two
functions, :func:`list_best_gaits` and :func:`load_trial_gait`. Both raise
:class:`StoreUnavailableError` with a readable reason when the store (or the packages
it needs) cannot be read, and the index page shows that reason.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from totter.errors import TotterError
from totter.fitness import race_key
from totter.gaits import get_representation
from totter.game import UPDATES_PER_SECOND
from totter.web.replay import GaitData, finite_json

#: How many trials the index page lists.
DEFAULT_LIMIT = 50


class StoreUnavailableError(TotterError, RuntimeError):
    """The experiment store cannot be read; the message says why."""


class TrialNotFoundError(StoreUnavailableError):
    """No such trial in the store."""


def _open(run_dir: Path) -> Any:
    try:
        from totter.experiments.store import Store, StoreError
    except ImportError as exc:
        raise StoreUnavailableError(f"the experiments package is not available ({exc})") from None
    try:
        return Store.open(run_dir)
    except (StoreError, OSError) as exc:
        raise StoreUnavailableError(_without_paths(str(exc), run_dir)) from None


def _without_paths(message: str, run_dir: Path) -> str:
    """``message`` with the store's paths replaced: the page has no business with them."""
    from totter.experiments.store import Store

    for path in sorted({str(Store.locate(run_dir)), str(run_dir)}, key=len, reverse=True):
        message = message.replace(path, "the store")
    return message


def _race(row: Any) -> tuple[int, float, float]:
    return race_key(row.status == "finished", row.distance, row.game_seconds)


def _best_evaluation(store: Any, trial_id: int) -> Any | None:
    """A trial's best successful budget evaluation, ranked as a race.

    A finish ranks by its time, ahead of any run that did not finish
    (:func:`totter.fitness.race_key`), whatever their fitness.

    Seeding runs use another limit and fitness, so they count only when a trial has
    no budget evaluation yet.
    """
    best = None
    rows = store.evaluations(trial_id)
    budget = [r for r in rows if getattr(r, "phase", "budget") == "budget"]
    for row in budget or rows:
        if row.status == "error" or not math.isfinite(row.fitness):
            continue
        if best is None or _race(row) < _race(best):
            best = row
    return best


def list_best_gaits(run_dir: Path, limit: int = DEFAULT_LIMIT) -> list[dict[str, Any]]:
    """The best evaluated gait of every trial in the store, ranked as a race.

    Finished runs come first, by finish time, then the others by distance
    (:func:`totter.fitness.race_key`); fitness is listed but does not rank.

    Args:
        run_dir: The run directory (or store file) given with ``--store``.
        limit: At most this many entries.

    Returns:
        One dict per trial: ``id`` (``trial:<id>``), ``name``, ``source``, ``arm``,
        ``trial_index``, ``representation``, ``fitness``, ``fitness_name``,
        ``distance``, ``game_seconds``, ``status``, ``finish_seconds`` (None unless it
        finished).

    Raises:
        StoreUnavailableError: When the store cannot be read.
    """
    store = _open(run_dir)
    try:
        out = []
        for trial in store.trials():
            best = _best_evaluation(store, trial.id)
            if best is None:
                continue
            out.append(
                {
                    "id": f"trial:{trial.id}",
                    "name": f"{trial.arm} #{trial.trial_index}",
                    "source": "store",
                    "arm": trial.arm,
                    "trial_index": trial.trial_index,
                    "representation": trial.config.get("representation"),
                    "fitness": float(best.fitness),
                    "fitness_name": trial.config.get("fitness"),
                    "distance": finite_json(float(best.distance)),
                    "game_seconds": finite_json(float(best.game_seconds)),
                    "status": best.status,
                    "finish_seconds": (
                        finite_json(float(best.game_seconds)) if best.status == "finished" else None
                    ),
                    "trial_status": trial.status,
                }
            )
    except Exception as exc:  # a store being written may be mid-change
        raise StoreUnavailableError(f"cannot read the store: {exc}") from None
    finally:
        store.close()
    out.sort(key=lambda e: race_key(e["status"] == "finished", e["distance"], e["game_seconds"]))
    return out[:limit]


def load_trial_gait(run_dir: Path, trial_id: int) -> GaitData:
    """The best gait of one trial, decoded to its key schedule.

    Args:
        run_dir: The run directory.
        trial_id: The trial's row id (from :func:`list_best_gaits`).

    Returns:
        The gait, with the stored outcome and fitness as extras and the trial's
        evaluation limit as ``max_updates``.

    Raises:
        StoreUnavailableError: When the store, the trial or its genome cannot be read.
    """
    store = _open(run_dir)
    try:
        try:
            trial = store.trial(trial_id)
        except Exception:  # the reason names the store's path: not for the page
            raise TrialNotFoundError(f"no trial {trial_id} in the store") from None
        best = _best_evaluation(store, trial.id)
        game_version = trial.game_version
    finally:
        store.close()
    if best is None:
        raise StoreUnavailableError(f"trial {trial_id} has no successful evaluation yet")
    rep_name = trial.config.get("representation")
    try:
        rep = get_representation(rep_name)
        decoded = rep.decode(rep.from_json(json.loads(best.genome)))
    except (ValueError, TypeError) as exc:
        raise StoreUnavailableError(f"trial {trial_id}'s genome does not decode: {exc}") from None
    seconds = trial.config.get("time_limit_seconds", 45.0)
    return GaitData(
        name=f"{trial.arm} #{trial.trial_index} (best)",
        schedule=decoded,
        representation=rep_name,
        genome=json.loads(best.genome),
        game_version=game_version,
        extra={
            "fitness": best.fitness,
            "distance": best.distance,
            "status": best.status,
            "game_seconds": best.game_seconds,
            "updates": best.updates,
            "max_updates": round(float(seconds) * UPDATES_PER_SECOND),
            "arm": trial.arm,
            "seed": trial.seed,
        },
    )
