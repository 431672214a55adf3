"""The one converter between the record types of an evaluation.

An evaluation's result lives in three shapes: :class:`~totter.evaluation.Evaluation`
(what an evaluator answers), :class:`~totter.experiments.store.EvaluationRow` (a stored
evaluation: the result with its phase, index and genome) and
:class:`~totter.experiments.store.MemoEntry` (a memoised result, keyed by what decides
it). The result fields are copied between them here only, so a field added to one is
added in one place.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from totter.experiments.store import EvaluationRow, MemoEntry


def _result(record: Any) -> dict[str, Any]:
    """The result fields of any record, with the stored types (int updates, floats)."""
    return {
        "status": record.status,
        "updates": int(record.updates),
        "distance": float(record.distance),
        "game_seconds": float(record.game_seconds),
        "fitness": float(record.fitness),
    }


def to_evaluation(record: EvaluationRow | MemoEntry) -> Any:
    """The :class:`~totter.evaluation.Evaluation` a stored row or a memo entry holds.

    The numbers are passed as stored (a replay must give the very same floats).
    """
    from totter.evaluation import Evaluation

    return Evaluation(
        fitness=record.fitness,
        distance=record.distance,
        game_seconds=record.game_seconds,
        status=record.status,
        updates=record.updates,
        error=getattr(record, "error", None),
    )


def to_row(evaluation: Any, phase: str, idx: int, genome: str) -> EvaluationRow:
    """The stored row of ``evaluation``: evaluation ``idx`` of ``phase``, of ``genome``."""
    return EvaluationRow(
        phase=phase, idx=idx, genome=genome, error=evaluation.error, **_result(evaluation)
    )


def to_memo(evaluation: Any, key: bytes) -> MemoEntry:
    """The memo entry of ``evaluation`` under ``key`` (see ``store.memo_key``)."""
    return MemoEntry(key=key, **_result(evaluation))


def row_to_tuple(row: EvaluationRow) -> tuple:
    """A row as a plain tuple (to send it between processes, e.g. to a Dask client)."""
    return dataclasses.astuple(row)


def row_from_tuple(values: Any) -> EvaluationRow:
    """Inverse of :func:`row_to_tuple`."""
    return EvaluationRow(*values)
