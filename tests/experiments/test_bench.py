"""``run_bench`` (``totter bench``) measures fresh work: no pass is answered by another's cache.

The process-wide prefix cache keeps the outcomes of every run it sees; a benchmark that
evaluates the same genomes twice through it times the cache, not the engine. Every
``rollout`` call the bench makes is recorded with the cache it was given and what that
cache held at the time.
"""

from __future__ import annotations

import numpy as np
import pytest

import totter.evaluation.engine as engine_evaluation
from totter.evaluation import EngineEvaluator
from totter.experiments.bench import run_bench
from totter.gaits import get_representation


@pytest.fixture
def rollout_calls(monkeypatch):
    """Every rollout of the engine evaluator: (batch size, cache, its hits+known before)."""
    calls = []
    real = engine_evaluation.rollout

    def recording(schedules, *args, cache=None, **kwargs):
        held = None if cache is None else (len(cache), cache.hits + cache.known)
        calls.append((len(schedules), cache, held))
        return real(schedules, *args, cache=cache, **kwargs)

    monkeypatch.setattr(engine_evaluation, "rollout", recording)
    return calls


def test_no_pass_shares_cached_outcomes(rollout_calls):
    gaits = 12
    # Warm the process-wide cache with the bench's own gaits, as an earlier pass would.
    rep = get_representation("bitmask")
    rng = np.random.default_rng(0)
    EngineEvaluator(rep).evaluate([rep.random(rng) for _ in range(gaits)])
    warm_cache = rollout_calls[0][1]
    assert warm_cache is not None
    rollout_calls.clear()

    figures = run_bench(gaits, 30, 0)

    engine_passes = [c for c in rollout_calls if c[0] == gaits][:2]
    assert len(engine_passes) == 2
    assert all(cache is None for _, cache, _ in engine_passes), "engine passes use a cache"
    trial_calls = rollout_calls[rollout_calls.index(engine_passes[1]) + 1 :]
    assert trial_calls, "the GA trial made no rollout"
    caches = {id(cache) for _, cache, _ in trial_calls if cache is not None}
    assert id(warm_cache) not in caches, "the GA trial reuses a cache from before the bench"
    first = next(c for c in trial_calls if c[1] is not None)
    assert first[2] == (0, 0), "the GA trial's cache was not empty at its start"
    # The counts reported are the trial's own cache's.
    trial_cache = first[1]
    assert figures["ga_prefix_cache"]["snapshot_hits"] == trial_cache.hits
    assert figures["ga_prefix_cache"]["known_outcomes"] == trial_cache.known
    assert figures["engine_prefix_cache"] is False
    assert any("prefix cache on" in line for line in figures["lines"])
    # Nothing the trial cached is left for the work after it.
    assert engine_evaluation.shared_prefix_cache() is not trial_cache


def test_second_engine_pass_plays_every_update(monkeypatch):
    """Both engine passes play the same number of updates: neither is answered from memory."""
    played = []
    real = engine_evaluation.rollout

    def counting(schedules, *args, cache=None, **kwargs):
        out = real(schedules, *args, cache=cache, **kwargs)
        if len(schedules) == 10:
            skipped = 0 if cache is None else cache.skipped_updates
            played.append((int(out.updates.sum()), skipped, cache is None))
        return out

    monkeypatch.setattr(engine_evaluation, "rollout", counting)
    run_bench(10, 30, 3)
    assert len(played) >= 2
    assert played[0] == played[1] and played[0][2], played
