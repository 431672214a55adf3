"""Speed benchmark: evaluations per second, local native threads versus a local Dask cluster.

Usage::

    python benchmarks/distributed.py [--quick] [--json] [--gaits N] [--workers W]
                                     [--search-width 256] [--search-steps 6]

Workload: a seeding pool of ``--gaits`` (default 20 000) random Bitmask gaits from the
gaits package (``Bitmask.random``: 20-40 letters from the 16 key masks, each held 150 ms),
each run until it ends or 1350 updates (45 game seconds).

- ``local``: one :class:`~totter.evaluation.EngineEvaluator` batch on all native threads
  of this machine (the default path, no Dask).
- ``dask``: a :class:`~totter.distributed.DaskEvaluator` on a ``LocalCluster`` of
  ``--workers`` (default 2) worker processes on 127.0.0.1, one task thread and one native
  thread each, with the default (automatic) batch size. Cluster start-up is timed
  separately and not counted.

The pool is split into ``--rounds`` (default 4) parts; each part runs on both sides, the
side going first alternating, so that load from other processes on a shared machine falls
on both alike. Both must give identical evaluations (checked). ``overhead ratio`` = dask
wall time / local wall time on the same cores (1.00 = no overhead); the ``CPU overhead
ratio`` compares the CPU seconds spent (worker processes, scheduler and client against
the local process), which other jobs' load on a shared machine hardly changes. To size batches, the
same cluster also runs a prefix of the pool at a few fixed batch sizes, and measures the
round trip of an empty task. Every measured pass plays gaits no earlier pass played (the
warm-up and the sweep draw their own), so no prefix cache answers a run it has seen; the
caches stay on, as in real runs, on both sides, and their hits are printed.
Then a sprint's beam (``--search-width`` games, the default beam's other settings) takes
``--search-steps`` steps on a local cluster of 1 worker and then of 2 (one task thread and
one native thread each; the first step, the workers' warm-up, not timed), and on native
threads here: the ``search scaling ratio`` is seconds a step on 1 worker / on 2, the runs
are checked identical (the lead game's exact bytes, the best keys, the engine updates), as
``totter sprint --scheduler`` promises.
``--quick`` is a smoke run on 600 gaits and a 16-wide beam; its timings mean little.
``--json`` ends stdout with one JSON line of the figures.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

# This script is named distributed.py: keep its folder off the import path, or
# ``import distributed`` (Dask) would import this file instead.
_HERE = Path(__file__).resolve().parent
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != _HERE]

import numpy as np  # noqa: E402

from totter.distributed import (  # noqa: E402
    DaskEvaluator,
    auto_batch_size,
    start_local_cluster,
)
from totter.evaluation import EngineEvaluator  # noqa: E402
from totter.gaits import get_representation  # noqa: E402
from totter.game import PrefixCache  # noqa: E402
from totter.search import BeamConfig, LocalEngine, SearchConfig, make_search  # noqa: E402

SEED = 2026


def usable_cpus() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not on Linux
        return os.cpu_count() or 1


def _noop() -> None:
    return None


def task_round_trip(client, n: int) -> float:
    """Mean seconds per empty task, submitted ``n`` at a time and gathered."""
    t0 = time.perf_counter()
    futures = [client.submit(_noop, pure=False) for _ in range(n)]
    client.gather(futures)
    return (time.perf_counter() - t0) / n


def _cpu_seconds() -> float:
    return time.process_time()


def cluster_cpu(client) -> float:
    """CPU seconds used so far by every worker process, the scheduler, and this process."""
    workers = sum(client.run(_cpu_seconds).values())
    return workers + client.run_on_scheduler(_cpu_seconds) + time.process_time()


def _worker_cache_counts() -> tuple[int, int]:
    """This process's shared prefix cache: runs started from a snapshot, runs answered."""
    from totter.evaluation.engine import shared_prefix_cache

    cache = shared_prefix_cache()
    return cache.hits, cache.known


def _reset_worker_cache() -> None:
    from totter.evaluation.engine import reset_shared_prefix_cache

    reset_shared_prefix_cache()


def search_steps(width: int, steps: int, workers: int | None) -> tuple[float, tuple]:
    """Seconds a step of a ``width``-wide beam, and what it reached (to compare).

    ``workers`` None: native threads here; else a fresh local cluster of that many
    workers (its first step warms them up and is not timed, nor is it here).
    """
    from totter.distributed.search_engine import DaskEngine

    config = SearchConfig(seed=SEED, params=BeamConfig(width=width, early_width=width), first=True)
    search = make_search(config)
    cluster = client = None
    if workers is None:
        engine = LocalEngine()
    else:
        cluster, client = start_local_cluster(workers, threads_per_worker=1)
        engine = DaskEngine(client, remote_only=True)  # 1 worker too: no run on the client
    try:
        search.step(engine)
        t0 = time.perf_counter()
        for _ in range(steps):
            search.step(engine)
        seconds = (time.perf_counter() - t0) / steps
    finally:
        if client is not None:
            client.close()
            cluster.close()
    reached = (search.beam[0].game.to_bytes(), search.best.keys.tobytes(), engine.played)
    return seconds, reached


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--gaits", type=int, default=20_000, help="seeding pool size")
    ap.add_argument("--workers", type=int, default=2, help="local cluster worker processes")
    ap.add_argument("--quick", action="store_true", help="smoke run (600 gaits)")
    ap.add_argument("--json", action="store_true", help="end with one JSON line")
    ap.add_argument("--rounds", type=int, default=4, help="alternating local/dask rounds")
    ap.add_argument("--search-width", type=int, default=256, help="games of the beam timed")
    ap.add_argument("--search-steps", type=int, default=6, help="beam steps timed")
    args = ap.parse_args(argv)
    n = 600 if args.quick else args.gaits
    if n < 1 or args.workers < 1 or args.search_width < 1 or args.search_steps < 1:
        ap.error("--gaits, --workers, --search-width and --search-steps must be positive")

    rep = get_representation("bitmask")
    rng = np.random.default_rng(SEED)
    pool = [rep.random(rng) for _ in range(n)]
    warm = [rep.random(rng) for _ in range(8)]  # never measured
    cpus = usable_cpus()
    print(f"pool: {n} random Bitmask gaits; {cpus} usable CPUs; cluster: {args.workers} workers")

    engine = EngineEvaluator("bitmask", threads=None, prefix_cache=PrefixCache())
    engine.evaluate(warm)  # warm up, as the cluster is warmed up below
    t0 = time.perf_counter()
    cluster, client = start_local_cluster(args.workers, threads_per_worker=1)
    t_start = time.perf_counter() - t0
    try:
        ev = DaskEvaluator("bitmask", client=client, threads=1)
        ev.evaluate(warm)  # warm the workers (imports)
        client.run(_reset_worker_cache)
        engine.prefix_cache = PrefixCache()
        c0, t0 = cluster_cpu(client), time.perf_counter()
        time.sleep(1 if args.quick else 3)
        idle = (cluster_cpu(client) - c0) / (time.perf_counter() - t0)
        slots = sum(client.nthreads().values())
        # Rounds alternate which side goes first, so that load from other processes on a
        # shared machine falls on both sides alike.
        rounds = max(1, min(args.rounds, n))
        bounds = np.linspace(0, n, rounds + 1).astype(int)
        local: list = []
        remote: list = []
        t_local = t_dask = cpu_local = cpu_dask = 0.0
        for r in range(rounds):
            part = pool[bounds[r] : bounds[r + 1]]
            for side in ("local", "dask") if r % 2 == 0 else ("dask", "local"):
                if side == "local":
                    c0, t0 = time.process_time(), time.perf_counter()
                    local += engine.evaluate(part)
                    t_local += time.perf_counter() - t0
                    cpu_local += time.process_time() - c0
                else:
                    c0, t0 = cluster_cpu(client), time.perf_counter()
                    remote += ev.evaluate(part)
                    t_dask += time.perf_counter() - t0
                    cpu_dask += cluster_cpu(client) - c0
        updates = sum(e.updates for e in local)
        batch = auto_batch_size(int(bounds[1] - bounds[0]), slots)
        print(
            f"local threads ({cpus}):             {n / t_local:8,.0f} evaluations/s  "
            f"({t_local:.1f} s)"
        )
        print(
            f"dask {args.workers}-worker local cluster: {n / t_dask:8,.0f} evaluations/s  "
            f"({t_dask:.1f} s; {rounds} rounds, batch {batch}, {ev.tasks - 1} tasks; "
            f"start-up {t_start:.1f} s)"
        )
        identical = remote == local
        dask_counts = [sum(c) for c in zip(*client.run(_worker_cache_counts).values(), strict=True)]
        local_cache = engine.prefix_cache
        print(
            f"prefix caches on, every gait played once per side: local {local_cache.hits} runs "
            f"from a snapshot, {local_cache.known} answered; dask workers {dask_counts[0]} "
            f"and {dask_counts[1]}"
        )
        print(f"identical results: {'yes' if identical else 'NO'}")
        ratio = t_dask / t_local
        cpu_ratio = cpu_dask / cpu_local
        print(f"overhead ratio (dask / local wall time): {ratio:.2f}")
        print(
            f"CPU overhead ratio (workers + scheduler + client CPU / local CPU): {cpu_ratio:.2f}"
            f"  ({cpu_dask:.1f} s / {cpu_local:.1f} s; hardly changed by other jobs' load)"
        )
        print(f"idle cluster housekeeping: {idle:.3f} of a core")

        rt = task_round_trip(client, 50 if args.quick else 200)
        per_gait = t_dask * slots / n
        print(
            f"empty-task round trip: {rt * 1e3:.1f} ms; one gait ~{per_gait * 1e3:.1f} ms per "
            f"worker thread, so a {batch}-gait task carries ~{batch * per_gait:.2f} s of work"
        )
        sweep: dict[str, float] = {}
        for size in (8, 64, 256):
            # Fresh gaits for each size: the workers' caches have seen every earlier one.
            prefix = [rep.random(rng) for _ in range(min(n, 300 if args.quick else 1500))]
            sized = DaskEvaluator("bitmask", client=client, threads=1, batch_size=size)
            t0 = time.perf_counter()
            sized.evaluate(prefix)
            sweep[str(size)] = len(prefix) / (time.perf_counter() - t0)
        print(
            f"batch size sweep ({len(prefix)} gaits): "
            + ", ".join(f"{k}: {v:,.0f}/s" for k, v in sweep.items())
        )
    finally:
        client.close()
        cluster.close()

    width, steps = (16, 2) if args.quick else (args.search_width, args.search_steps)
    per_step = {}
    reached = {}
    for name, workers in (("local", None), ("1 worker", 1), ("2 workers", 2)):
        per_step[name], reached[name] = search_steps(width, steps, workers)
    same_search = len(set(reached.values())) == 1
    search_ratio = per_step["1 worker"] / per_step["2 workers"]
    print(
        f"search ({width}-wide beam, {steps} steps): "
        + ", ".join(f"{k} {v:.2f} s a step" for k, v in per_step.items())
    )
    print(f"search scaling ratio (1 worker / 2 workers, seconds a step): {search_ratio:.2f}")
    print(f"identical search runs: {'yes' if same_search else 'NO'}")
    identical = identical and same_search

    if args.json:
        print(
            json.dumps(
                {
                    "quick": args.quick,
                    "search_width": width,
                    "search_steps": steps,
                    "search_seconds_per_step": per_step,
                    "search_scaling_ratio": search_ratio,
                    "search_identical": same_search,
                    "gaits": n,
                    "cpus": cpus,
                    "workers": args.workers,
                    "updates": updates,
                    "local_evaluations_per_second": n / t_local,
                    "dask_evaluations_per_second": n / t_dask,
                    "overhead_ratio": ratio,
                    "cpu_overhead_ratio": cpu_ratio,
                    "idle_cluster_cores": idle,
                    "identical": identical,
                    "local_prefix_cache": {"hits": local_cache.hits, "known": local_cache.known},
                    "dask_prefix_cache": {"hits": dask_counts[0], "known": dask_counts[1]},
                    "rounds": rounds,
                    "batch_size": batch,
                    "task_round_trip_ms": rt * 1e3,
                    "cluster_start_seconds": t_start,
                    "batch_sweep": sweep,
                }
            )
        )
    return 0 if identical else 1


if __name__ == "__main__":
    sys.exit(main())
