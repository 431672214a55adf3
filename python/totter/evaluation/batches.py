"""Several evaluators' batches at once: those that can share one engine call share it.

An evaluator that can join others in one native call says so with ``batch_key()``: two
evaluators with equal keys (not ``None``) are evaluated together by the class method
``evaluate_batches`` of the first one's type, which returns one result list per batch,
each what that evaluator's own ``evaluate`` would return (the engine's results do not
depend on what else a batch holds). The experiment runner uses it to put the children of
many trials into one batch, so that the engine's lanes are full. A caller may give
``threads``, the native threads of that call in place of the evaluators' own (a run's bits
do not depend on them), so that a worker process can use cores another has freed; it is
passed to the class method only when given, so one that does not take it still works.
"""

from __future__ import annotations

from collections.abc import Hashable, Sequence
from typing import Any

from totter.gaits.base import Genome

#: One evaluator and the genomes it is asked to evaluate.
Request = tuple[Any, Sequence[Genome]]


def batch_key(evaluator: Any) -> Hashable | None:
    """What decides whether ``evaluator`` may share an engine call (``None``: never).

    Only a class that defines both ``batch_key`` and ``evaluate_batches`` takes part: a
    wrapper that forwards unknown attributes to another evaluator (and evaluates in its
    own way, such as on a cluster) is evaluated alone.
    """
    cls = type(evaluator)
    key = getattr(cls, "batch_key", None)
    if not callable(key) or not callable(getattr(cls, "evaluate_batches", None)):
        return None
    return key(evaluator)


def evaluate_batches(requests: Sequence[Request], threads: int | None = None) -> list[list[Any]]:
    """Evaluate every request; one result list per request, in order.

    Requests whose evaluators have equal :func:`batch_key` go to the engine in one call;
    the others are evaluated one by one with their own ``evaluate``.

    Args:
        requests: (evaluator, genomes) pairs.
        threads: Native threads for the shared calls (None: each group's evaluators'
            own). No result depends on it.
    """
    out: list[list[Any] | None] = [None] * len(requests)
    groups: dict[Hashable, list[int]] = {}
    for i, (evaluator, genomes) in enumerate(requests):
        key = batch_key(evaluator)
        if key is None:
            out[i] = list(evaluator.evaluate(genomes))
        else:
            groups.setdefault(key, []).append(i)
    for members in groups.values():
        first = requests[members[0]][0]
        group = [requests[i] for i in members]
        if threads is None:
            results = type(first).evaluate_batches(group)
        else:
            results = type(first).evaluate_batches(group, threads=threads)
        if len(results) != len(members):
            raise RuntimeError(
                f"{type(first).__name__}.evaluate_batches returned {len(results)} result "
                f"lists for {len(members)} batches"
            )
        for i, got in zip(members, results, strict=True):
            out[i] = list(got)
    return out  # type: ignore[return-value]
