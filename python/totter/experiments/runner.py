"""Run trials and studies: the documented entry points, gathered from their modules.

- :mod:`~totter.experiments.trial`: one trial (:func:`run_trial`, :class:`TrialResult`).
- :mod:`~totter.experiments.recording`: the recording evaluator (store and replay).
- :mod:`~totter.experiments.local`: :func:`create_run` and the local executor
  :func:`execute_run` (worker processes from :mod:`~totter.experiments.workers`).
- :mod:`~totter.experiments.progress`: the progress display and :class:`RunOutcome`.
- The Dask executor: :mod:`totter.distributed.executor`.
"""

from __future__ import annotations

from totter.experiments.local import create_run, default_workers, execute_run
from totter.experiments.progress import RunOutcome
from totter.experiments.recording import (
    EvaluationCounter,
    RecordingEvaluator,
    ReplayMismatchError,
    TrialInterruptedError,
    genome_json,
)
from totter.experiments.store import StoreError
from totter.experiments.trial import TrialResult, run_stored_trial, run_trial
from totter.experiments.workers import single_threaded_libraries

__all__ = [
    "EvaluationCounter",
    "RecordingEvaluator",
    "ReplayMismatchError",
    "RunOutcome",
    "StoreError",
    "TrialInterruptedError",
    "TrialResult",
    "create_run",
    "default_workers",
    "execute_run",
    "genome_json",
    "run_stored_trial",
    "run_trial",
    "single_threaded_libraries",
]
