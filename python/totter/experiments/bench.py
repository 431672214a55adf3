"""How fast evaluations go: the engine alone and a GA trial on top of it (``totter bench``).

Every pass measures fresh work. The engine passes run with no prefix cache (a cache that
had seen the gaits, as the process-wide one has after the first pass, would answer them
without playing), and the GA trial starts from an empty process-wide cache, as a fresh
``totter evolve`` does; the cache then works for the trial as in any run, and its hits
are reported beside the figure.
"""

from __future__ import annotations

import time
from typing import Any

from totter.experiments.config import TrialConfig


def _cache_stats(cache: Any) -> dict[str, int]:
    """What a prefix cache did: runs started from a snapshot, runs answered outright."""
    return {
        "snapshot_hits": int(cache.hits),
        "known_outcomes": int(cache.known),
        "skipped_updates": int(cache.skipped_updates),
        "played_updates": int(cache.played_updates),
    }


def run_bench(gaits: int, evaluations: int, seed: int) -> dict[str, Any]:
    """The figures of ``totter bench``: engine passes with no cache, a GA trial on its own.

    Returns:
        The rates, the GA trial's prefix-cache counts, and ``lines``, the text to print.
    """
    import numpy as np

    from totter.evaluation import EngineEvaluator
    from totter.evaluation.engine import reset_shared_prefix_cache, shared_prefix_cache
    from totter.experiments.local import default_workers
    from totter.experiments.trial import run_trial
    from totter.gaits import get_representation
    from totter.game import DEFAULT_MAX_UPDATES

    rep = get_representation("bitmask")
    rng = np.random.default_rng(seed)
    genomes = [rep.random(rng) for _ in range(gaits)]
    rates = {}
    for label, threads in (("1 thread", 1), ("all threads", None)):
        ev = EngineEvaluator(
            rep, max_updates=DEFAULT_MAX_UPDATES, threads=threads, prefix_cache=False
        )
        t0 = time.perf_counter()
        ev.evaluate(genomes)
        rates[label] = gaits / (time.perf_counter() - t0)
    cfg = TrialConfig(init="random", evaluations=evaluations, seed=seed)
    reset_shared_prefix_cache()  # the trial's evaluators share a new, empty cache
    cache = shared_prefix_cache()
    t0 = time.perf_counter()
    result = run_trial(cfg, threads=1)
    ga_rate = result.evaluations / (time.perf_counter() - t0)
    ga_cache = _cache_stats(cache)
    reset_shared_prefix_cache()  # what the trial cached is not left to later work
    ratio = ga_rate / rates["1 thread"]
    lines = [
        f"engine alone, {gaits} random Bitmask gaits, 45 s limit, no prefix cache: "
        f"{rates['1 thread']:,.0f} evaluations/s on 1 thread, "
        f"{rates['all threads']:,.0f}/s on all {default_workers()} cores",
        f"steady-state GA trial ({evaluations} evaluations, 1 engine thread): "
        f"{ga_rate:,.0f} evaluations/s",
        f"  prefix cache on, empty at the start (as in any run): "
        f"{ga_cache['snapshot_hits']} runs started from a snapshot, "
        f"{ga_cache['known_outcomes']} answered from a kept outcome",
        f"GA / engine ratio (1 thread): {ratio:.2f}",
    ]
    return {
        "engine_evaluations_per_second_1_thread": round(rates["1 thread"], 1),
        "engine_evaluations_per_second_all_threads": round(rates["all threads"], 1),
        "engine_prefix_cache": False,
        "ga_evaluations_per_second": round(ga_rate, 1),
        "ga_prefix_cache": ga_cache,
        "ga_over_engine": round(ratio, 3),
        "lines": lines,
    }
