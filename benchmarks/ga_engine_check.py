"""Engine check: a steady-state Bitmask GA with Seeding(500, 25) and 1000 evaluations.

For each seed, prints the seeding pool's best distance (20 s limit), the seeded
population's best distance and fitness (evaluated with the 45 s limit), the run's best
distance and fitness after the budget, and whether the best distance improved on the
seeded population's best. Usage::

    python benchmarks/ga_engine_check.py [--seeds 5] [--budget 1000] [--pool 500]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from totter.evaluation import EngineEvaluator
from totter.ga import GAConfig, make_algorithm
from totter.game import PrefixCache


def run_check(seed: int, budget: int = 1000, pool: int = 500, threads: int | None = None):
    """One trial; returns a dict of its figures."""
    config = GAConfig(
        algorithm="steady-state", representation="bitmask", population=25, init="seeded", pool=pool
    )
    # A cache of its own: each seed's evaluations/s is its own work, not runs an earlier
    # seed left in the process-wide cache.
    evaluator = EngineEvaluator(
        "bitmask", fitness="paper", max_updates=1350, threads=threads, prefix_cache=PrefixCache()
    )
    ga = make_algorithm(config, np.random.default_rng(seed), budget=budget)
    t0 = time.perf_counter()
    history = ga.run(evaluator)
    seconds = time.perf_counter() - t0
    initial = history.distance[: config.population]
    return {
        "seed": seed,
        "pool_best_m": history.seeding.pool_best,
        "seeded_best_m": max(initial),
        "seeded_best_fitness": history.initial_best_fitness,
        "final_best_m": history.best_distance,
        "final_best_fitness": history.best_fitness[-1],
        "final_mean_fitness": history.mean_fitness[-1],
        "improved": history.best_distance > max(initial),
        "seconds": seconds,
        "evaluations": len(history) + history.seeding.evaluations,
        "cache_hits": evaluator.prefix_cache.hits + evaluator.prefix_cache.known,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--first-seed", type=int, default=0)
    parser.add_argument("--budget", type=int, default=1000)
    parser.add_argument("--pool", type=int, default=500)
    parser.add_argument("--threads", type=int, default=None)
    args = parser.parse_args()
    print(
        f"steady-state Bitmask GA, Seeding({args.pool}, 25), {args.budget} evaluations, "
        "paper fitness, 45 s limit (seeding: distance, 20 s); each seed with a prefix cache "
        "of its own (cache hits: its runs started from a snapshot or answered outright)"
    )
    header = (
        f"{'seed':>4} {'pool best m':>11} {'seeded best m':>13} {'seeded best F':>13} "
        f"{'final best m':>12} {'final best F':>12} {'final MAF':>9} {'improved':>8} "
        f"{'evals/s':>7} {'cache hits':>10}"
    )
    print(header)
    rows = []
    for seed in range(args.first_seed, args.first_seed + args.seeds):
        r = run_check(seed, args.budget, args.pool, args.threads)
        rows.append(r)
        print(
            f"{r['seed']:>4} {r['pool_best_m']:>11.1f} {r['seeded_best_m']:>13.1f} "
            f"{r['seeded_best_fitness']:>13.2f} {r['final_best_m']:>12.1f} "
            f"{r['final_best_fitness']:>12.2f} {r['final_mean_fitness']:>9.2f} "
            f"{'yes' if r['improved'] else 'no':>8} {r['evaluations'] / r['seconds']:>7.0f} "
            f"{r['cache_hits']:>10}",
            flush=True,
        )
    n_up = sum(r["improved"] for r in rows)
    gain = np.mean([r["final_best_m"] - r["seeded_best_m"] for r in rows])
    print(
        f"improved on {n_up}/{len(rows)} seeds; mean best-distance gain {gain:+.1f} m; "
        f"mean seeded best {np.mean([r['seeded_best_m'] for r in rows]):.1f} m -> "
        f"final best {np.mean([r['final_best_m'] for r in rows]):.1f} m; "
        f"{sum(r['seconds'] for r in rows):.1f} s in all"
    )


if __name__ == "__main__":
    main()
