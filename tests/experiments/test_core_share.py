"""A worker out of trials gives its core to the others: rounds run on their share of cores."""

import multiprocessing
from typing import ClassVar

import numpy as np
import pytest

from totter.evaluation import EngineEvaluator
from totter.evaluation.batches import evaluate_batches
from totter.evaluation.controller import ControllerEvaluator
from totter.experiments import workers
from totter.experiments.interleave import TrialPool
from totter.experiments.store import StoreError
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


def _dealt(ids, workers_=2):
    return workers.DealtQueues(multiprocessing.get_context("spawn"), ids, workers_)


def test_a_worker_whose_queue_is_empty_leaves_the_share(monkeypatch, tmp_path):
    share = CoreShare(multiprocessing.Value("i", 2), 2)
    monkeypatch.setattr(workers, "_TRIALS", _dealt([]))
    monkeypatch.setattr(workers, "_CORE_SHARE", share)
    statuses, _ = queued_trials_task(str(tmp_path / "unused"), 1, 4)
    assert statuses == []
    assert share.running.value == 1 and share.threads() == 2
    # A worker whose trial fails (here: no store) leaves too: the other is not held to
    # one core.
    monkeypatch.setattr(workers, "_TRIALS", _dealt([7]))
    with pytest.raises(StoreError):
        queued_trials_task(str(tmp_path / "no store here"), 1, 4)
    assert share.running.value == 0


def test_trials_are_dealt_in_turn_and_an_idle_worker_takes_the_others_unbegun():
    trials = _dealt([10, 11, 12, 13, 14])
    first, second = trials.claim(), trials.claim()
    assert (first, second) == (0, 1)
    # Longest first, dealt in turn: each worker's own queue holds every other trial, and
    # a trial is there the moment the parent dealt it (no pipe to flush).
    assert [trials.take(second), trials.take(second)] == [11, 13]
    # Its own queue empty, a worker takes what the other has not begun, in order.
    assert trials.take(second) == 10
    assert [trials.take(first), trials.take(first)] == [12, 14]
    assert trials.take(first) is None and trials.take(second) is None
    assert trials.claim() == 0  # a third claim (a process running a second task) wraps


def test_a_worker_takes_trials_from_its_own_queue_first(monkeypatch):
    monkeypatch.setattr(workers, "_TRIALS", _dealt([1, 2, 3]))
    monkeypatch.setattr(workers, "_OWN_QUEUE", 1)
    assert list(workers._queued_ids()) == [2, 1, 3]
    monkeypatch.setattr(workers, "_TRIALS", None)
    assert list(workers._queued_ids()) == []
