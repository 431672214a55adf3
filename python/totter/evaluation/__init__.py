"""Evaluators: turn batches of genomes into :class:`Evaluation` results.

:class:`Evaluator` is the protocol (``evaluate(genomes) -> list[Evaluation]``, plus
``representation`` and ``max_updates``); :class:`EngineEvaluator` is the default, which
runs a whole batch in one native threaded ``rollout`` call.
"""

from totter.evaluation.base import STATUSES, Evaluation, Evaluator
from totter.evaluation.controller import ControllerEvaluator, evaluator_for
from totter.evaluation.engine import EngineEvaluator

__all__ = [
    "STATUSES",
    "ControllerEvaluator",
    "EngineEvaluator",
    "Evaluation",
    "Evaluator",
    "evaluator_for",
]
