"""Evaluators: turn batches of genomes into :class:`Evaluation` results.

:class:`Evaluator` is the protocol (``evaluate(genomes) -> list[Evaluation]``, plus
``representation`` and ``max_updates``); :class:`EngineEvaluator` is the default, which
runs a whole batch in one native threaded ``rollout`` call.
"""

from totter.evaluation.base import STATUSES, Evaluation, Evaluator
from totter.evaluation.engine import EngineEvaluator

__all__ = ["STATUSES", "EngineEvaluator", "Evaluation", "Evaluator"]
