"""The prefix cache (totter.game.PrefixCache) changes how long runs take, never results."""

import numpy as np
import pytest

from totter.evaluation import EngineEvaluator
from totter.evaluation.engine import reset_shared_prefix_cache, shared_prefix_cache
from totter.gaits import get_representation
from totter.game import PrefixCache, rollout


def _family(rng: np.random.Generator, n_parents: int, n_children: int) -> list[np.ndarray]:
    """Parents, and children equal to a parent up to a cut and different after it."""
    parents = [
        rng.integers(0, 16, size=int(rng.integers(60, 200)), dtype=np.uint8)
        for _ in range(n_parents)
    ]
    out = list(parents)
    for c in range(n_children):
        child = parents[c % n_parents].copy()
        cut = int(rng.integers(0, child.size))
        if c % 2:
            child[cut:] = rng.integers(0, 16, size=child.size - cut, dtype=np.uint8)
        else:
            # Same effect: W added where Q is held, P where O is.
            child[cut:] |= np.where(child[cut:] & 8, 4, 0).astype(np.uint8)
            child[cut:] |= np.where(child[cut:] & 2, 1, 0).astype(np.uint8)
        out.append(child)
    return out


@pytest.mark.parametrize("threads", [1, 2])
def test_rollout_with_a_cache_gives_the_same_bits(threads):
    rows = _family(np.random.default_rng(3), 5, 40)
    cache = PrefixCache()
    for limit in (600, 1350):
        plain = rollout(rows, limit)
        cached = rollout(rows, limit, threads=threads, cache=cache)
        assert list(cached.status) == list(plain.status)
        assert np.array_equal(cached.updates, plain.updates)
        assert cached.distance.tobytes() == plain.distance.tobytes()
        assert cached.game_seconds.tobytes() == plain.game_seconds.tobytes()
    # The children really resumed or were answered, or the comparison proves nothing.
    assert cache.hits + cache.known >= 40 and cache.hits > 10 and cache.known > 10
    assert cache.skipped_updates > 10 * 50
    assert 0 < len(cache) <= cache.config["checkpoints"] + cache.config["finals"]


def test_the_cache_counts_what_it_played_skipped_and_knew():
    rng = np.random.default_rng(12)
    rows = [rng.integers(0, 16, size=97 + i, dtype=np.uint8) for i in range(8)]
    cache = PrefixCache()
    first = rollout(rows, 500, cache=cache)
    # Unrelated schedules: everything is played, nothing skipped or known.
    assert cache.played_updates == int(first.updates.sum())
    assert cache.hits == 0 and cache.known == 0
    # The same batch again: every run is known, nothing more is played.
    again = rollout(rows, 500, cache=cache)
    assert np.array_equal(again.updates, first.updates)
    assert cache.known == len(rows) and cache.played_updates == int(first.updates.sum())


def test_a_trace_ignores_the_cache():
    rows = _family(np.random.default_rng(4), 2, 4)
    cache = PrefixCache()
    rollout(rows, 200, cache=cache)
    hits = cache.hits
    traced = rollout(rows, 200, trace=True, cache=cache)
    assert cache.hits == hits
    assert np.array_equal(traced.trace, rollout(rows, 200, trace=True).trace, equal_nan=True)


def test_engine_evaluator_results_do_not_depend_on_the_cache():
    rep = get_representation("bitmask")
    rng = np.random.default_rng(8)
    # Random genomes, and two that stand for 20 s (and 45 s) without falling.
    genomes = [rep.random(rng) for _ in range(4)] + [["D"] * 20, ["H", "I"] * 10]
    # Children: a parent's genes up to a cut, then another parent's.
    for k in range(18):
        a, b = genomes[k % 6], genomes[(k + 1) % 6]
        cut = int(rng.integers(1, min(len(a), len(b))))
        genomes.append(list(a[:cut]) + list(b[cut:]))
    cache = PrefixCache()
    with_cache = EngineEvaluator("bitmask", threads=1, prefix_cache=cache).evaluate(genomes)
    without = EngineEvaluator("bitmask", threads=1, prefix_cache=False).evaluate(genomes)
    assert with_cache == without
    assert cache.hits > 0
    # A batch seen before is answered from kept outcomes.
    again = EngineEvaluator("bitmask", threads=1, prefix_cache=cache).evaluate(genomes)
    assert again == without
    assert cache.known >= len(genomes)
    # Seeding then budget: the 45 s runs continue the 20 s runs that stood.
    fresh = PrefixCache(horizon=100)
    seed = EngineEvaluator("bitmask", fitness="distance", max_updates=600, prefix_cache=fresh)
    stood = [e.status == "timeout" for e in seed.evaluate(genomes)]
    assert any(stood)
    skipped = fresh.skipped_updates
    budget = EngineEvaluator("bitmask", threads=1, prefix_cache=fresh).evaluate(genomes)
    assert budget == without
    assert fresh.skipped_updates - skipped >= 600 * sum(stood)


def test_default_evaluators_share_the_process_cache():
    a = EngineEvaluator("bitmask")
    b = EngineEvaluator("keystroke", fitness="distance", max_updates=600)
    assert a.prefix_cache is b.prefix_cache is shared_prefix_cache()
    assert a.variant(max_updates=300).prefix_cache is a.prefix_cache
    assert EngineEvaluator("bitmask", prefix_cache=False).prefix_cache is None
    old = shared_prefix_cache()
    reset_shared_prefix_cache()
    assert shared_prefix_cache() is not old and len(shared_prefix_cache()) == 0
    assert a.prefix_cache is old and EngineEvaluator("bitmask").prefix_cache is not old
    assert EngineEvaluator("bitmask", prefix_cache=False).variant().prefix_cache is None


@pytest.mark.parametrize(
    "kwargs",
    [{"every": 0}, {"horizon": -1}, {"checkpoints": 1.5}, {"finals": True}, {"every": "10"}],
)
def test_bad_cache_settings_are_clear_errors(kwargs):
    with pytest.raises(ValueError, match="PrefixCache"):
        PrefixCache(**kwargs)


def test_bad_cache_arguments_are_clear_errors():
    with pytest.raises(TypeError, match="cache must be a PrefixCache"):
        rollout([np.zeros(5, np.uint8)], 10, cache="yes")
    with pytest.raises(TypeError, match="prefix_cache must be"):
        EngineEvaluator("bitmask", prefix_cache="yes")
