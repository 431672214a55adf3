"""Speed benchmark: environment steps per second, single env against the vector forms.

Usage::

    python benchmarks/envs.py [--json] [--quick] [--steps N] [--envs 16,64,256]

Workloads, all in the same run, all with random actions drawn up front (a seeded
``numpy.random.Generator``; sub-environments reset when their episode ends, so falls and
resets are part of the cost), ``frame_skip=1`` (one step = one game update):

- ``single``: one ``QWOPEnv`` stepped from Python (the baseline: ratio 1.0);
- ``sync``: Gymnasium's ``SyncVectorEnv`` of N ``QWOPEnv`` (Python loop over envs);
- ``native-1t`` / ``native``: ``QWOPVectorEnv`` (one native call per step for all N
  games) on one thread and on all threads.

Each line reports steps per second (a vector step of N envs counts N steps) and the ratio
against ``single``. ``--json`` ends stdout with one JSON line of the figures; ``--quick``
runs a tiny version (a smoke test; its timings mean little).
"""

from __future__ import annotations

import argparse
import json
import os
import time

import numpy as np


def _actions(rng: np.random.Generator, steps: int, n: int) -> np.ndarray:
    # Held for 5 steps at a time, as a rough stand-in for a gait.
    base = rng.integers(16, size=(steps // 5 + 1, n))
    return np.repeat(base, 5, axis=0)[:steps]


def bench_single(steps: int, rng: np.random.Generator) -> float:
    from totter.envs import QWOPEnv

    env = QWOPEnv()
    env.reset(seed=0)
    acts = _actions(rng, steps, 1)[:, 0].tolist()
    t0 = time.perf_counter()
    for a in acts:
        _, _, term, trunc, _ = env.step(a)
        if term or trunc:
            env.reset()
    return steps / (time.perf_counter() - t0)


def bench_sync(steps: int, n: int, rng: np.random.Generator) -> float:
    import gymnasium as gym

    from totter.envs import QWOPEnv

    envs = gym.vector.SyncVectorEnv([QWOPEnv for _ in range(n)])
    envs.reset(seed=0)
    acts = _actions(rng, steps, n)
    t0 = time.perf_counter()
    for a in acts:
        envs.step(a)
    rate = steps * n / (time.perf_counter() - t0)
    envs.close()
    return rate


def bench_native(steps: int, n: int, threads: int | None, rng: np.random.Generator) -> float:
    from totter.envs import QWOPVectorEnv

    envs = QWOPVectorEnv(num_envs=n, threads=threads)
    envs.reset(seed=0)
    acts = _actions(rng, steps, n)
    t0 = time.perf_counter()
    for a in acts:
        envs.step(a)
    return steps * n / (time.perf_counter() - t0)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--json", action="store_true", help="end with one JSON line")
    p.add_argument("--quick", action="store_true", help="tiny run (smoke test)")
    p.add_argument("--steps", type=int, default=3000, help="steps per workload (single)")
    p.add_argument("--envs", default="16,64,256", help="vector sizes, comma-separated")
    args = p.parse_args(argv)
    steps = 200 if args.quick else args.steps
    sizes = [4] if args.quick else [int(s) for s in args.envs.split(",")]
    cores = os.cpu_count() or 1
    rng = np.random.default_rng(2026)
    results: dict[str, float] = {}
    single = bench_single(steps, rng)
    results["single"] = single
    print(f"single              : {single:>10,.0f} steps/s  (1.00x)")
    for n in sizes:
        vsteps = max(20, steps // n * 4) if not args.quick else 50
        for name, rate in (
            (f"sync[{n}]", bench_sync(vsteps, n, rng)),
            (f"native-1t[{n}]", bench_native(vsteps, n, 1, rng)),
            (f"native[{n}]", bench_native(vsteps, n, None, rng)),
        ):
            results[name] = rate
            print(f"{name:<20}: {rate:>10,.0f} steps/s  ({rate / single:.2f}x)")
    print(f"(threads: all = {cores}; one step = one game update; ratios vs single, same run)")
    if args.json:
        print(
            json.dumps(
                {
                    "quick": args.quick,
                    "threads_all": cores,
                    "steps_per_second": results,
                    "ratio_vs_single": {k: v / single for k, v in results.items()},
                }
            )
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
