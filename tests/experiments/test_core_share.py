"""A worker out of trials gives its core to the others: rounds run on their share of cores."""

import multiprocessing
import queue
from typing import ClassVar

import numpy as np
import pytest

from totter.evaluation import EngineEvaluator
from totter.evaluation.batches import evaluate_batches
from totter.evaluation.controller import ControllerEvaluator
from totter.experiments import workers
from totter.experiments.interleave import TrialPool
from totter.experiments.workers import CoreShare, queued_trials_task


class _Recording:
    """An evaluator that shares calls and records the threads each call was given."""

    representation = None
    max_updates = 1
    calls: ClassVar[list] = []

    def batch_key(self):
        return "recording"

    @classmethod
    def evaluate_batches(cls, requests, threads=None):
        cls.calls.append((len(requests), threads))
        return [[g + 1 for g in genomes] for _, genomes in requests]


def _job(k):
    def job(hook, stopped):
        ev = hook(_Recording(), "budget")
        return [ev.evaluate([k, step])[1] for step in range(3)]

    return job


def test_each_round_runs_on_the_threads_the_pool_is_given_when_asked():
    _Recording.calls = []
    asked = iter([1, 2, 2, 5])
    got = TrialPool(slots=2, threads=lambda: next(asked)).run([_job(0), _job(1)])
    assert got == [[1, 2, 3], [1, 2, 3]]  # every result its own
    # Three rounds of two trials' batches, each on the threads asked for just before it.
    assert _Recording.calls == [(2, 1), (2, 2), (2, 2)]
    _Recording.calls = []
    TrialPool(slots=2).run([_job(0), _job(1)])
    assert _Recording.calls == [(2, None)] * 3  # no override: the evaluators' own
    with pytest.raises(ValueError, match="threads must be a callable"):
        TrialPool(slots=2, threads=2)


def test_engine_and_controller_batches_give_the_same_bits_on_any_threads():
    rng = np.random.default_rng(3)
    ev = EngineEvaluator("bitmask", max_updates=240, threads=1, prefix_cache=False)
    genomes = [ev.representation.random(rng) for _ in range(12)]
    one = evaluate_batches([(ev, genomes[:5]), (ev, genomes[5:])])
    two = evaluate_batches([(ev, genomes[:5]), (ev, genomes[5:])], threads=2)
    assert one == two and len(one[0]) == 5 and len(one[1]) == 7
    ctl = ControllerEvaluator("controller", max_updates=150, threads=1)
    weights = [ctl.representation.random(rng) for _ in range(6)]
    assert evaluate_batches([(ctl, weights)]) == evaluate_batches([(ctl, weights)], threads=2)


def test_the_cores_go_to_the_workers_still_running():
    share = CoreShare(multiprocessing.Value("i", 3), 4)
    assert share.threads() == 1  # 4 cores among 3 workers: one thread each
    share.leave()
    assert share.threads() == 2
    share.leave()
    assert share.threads() == 4  # the last worker takes every core
    share.leave()
    assert share.threads() == 4  # never zero, never a division by zero


def test_a_worker_whose_queue_is_empty_leaves_the_share(monkeypatch, tmp_path):
    share = CoreShare(multiprocessing.Value("i", 2), 2)
    monkeypatch.setattr(workers, "_TRIAL_QUEUE", queue.Queue())
    monkeypatch.setattr(workers, "_CORE_SHARE", share)
    statuses, _ = queued_trials_task(str(tmp_path / "unused"), 1, 4)
    assert statuses == []
    assert share.running.value == 1 and share.threads() == 2
    # A worker that fails leaves too: the other is not held to one core.
    bad = queue.Queue()
    bad.put("not an id")
    monkeypatch.setattr(workers, "_TRIAL_QUEUE", bad)
    with pytest.raises(ValueError):
        queued_trials_task(str(tmp_path / "unused"), 1, 4)
    assert share.running.value == 0
