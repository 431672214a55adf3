"""Speed benchmark: native engine updates per second against a stock pybox2d baseline.

Usage::

    python benchmarks/engine.py [--json] [--quick] [--repeats N]

Workloads (the same schedules for the engine and the baseline, in the same run):

- ``reference``: the 40 schedules of the shared dev reference set, run to 1350 updates
  (or until the game ends). If the shared set is absent, 40 stand-ins are used instead
  (its 8 hand-made schedules rebuilt from their description plus 32 seeded random gaits)
  and the output says so.
- ``random``: 2000 random Bitmask gaits (20-40 letters from the 16 key subsets, each held
  150 ms: update k uses letter floor(2k/9) mod L), run until they end (at most 1350).

The native engine runs every schedule on one thread and on all threads (best of
``--repeats`` timings, alternating the two). The pybox2d baseline
(``benchmarks/pybox2d_qwop.py``, driven from Python) runs on one thread, and in one
process per core, on a prefix of each workload (the reference schedules truncated to 300
updates, the first 200 random gaits). Every rate counts only updates actually simulated,
so the rates compare although the counts differ.

Headline figures: ``ratio_vs_baseline`` = native one thread / pybox2d one thread and
``thread_scaling`` = native all threads / native one thread, each the *lower* of the two
workloads' values (wall clock). ``ratio_vs_baseline_cpu`` is the same ratio per CPU
second, which other processes on a shared machine disturb less. ``--json`` ends stdout
with one JSON line holding them and the raw figures. ``--quick`` runs a tiny version (a
smoke test; its timings mean little).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import sys
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
REFERENCE_DIR = Path(
    os.environ.get("TOTTER_REFERENCE_DIR", HERE.parents[1] / "shared" / "reference")
)
MAX_UPDATES = 1350
SEED = 2026


def bitmask_gait(letters: np.ndarray, n: int) -> np.ndarray:
    """Masks of a Bitmask gait for ``n`` updates: update k holds letter floor(2k/9) mod L."""
    k = np.arange(n)
    return np.asarray(letters, dtype=np.uint8)[(2 * k // 9) % len(letters)]


def random_gaits(count: int, rng: np.random.Generator, n: int = MAX_UPDATES) -> np.ndarray:
    """``count`` random Bitmask gaits (20-40 letters from the 16 masks) as (count, n) uint8."""
    out = np.empty((count, n), dtype=np.uint8)
    for i in range(count):
        out[i] = bitmask_gait(rng.integers(0, 16, size=int(rng.integers(20, 41))), n)
    return out


def _pattern(phases: list[tuple[int, int]], n: int, lead: Sequence[int] = ()) -> np.ndarray:
    one = [m for m, k in phases for _ in range(k)]
    seq = list(lead) + one * (n // len(one) + 1)
    return np.array(seq[:n], dtype=np.uint8)


def reference_schedules() -> tuple[np.ndarray, str]:
    """The dev reference schedules (40, 1350), or stand-ins; and where they came from."""
    path = REFERENCE_DIR / "dev" / "dev.npz"
    if path.is_file():
        with np.load(path) as d:
            return d["masks"].astype(np.uint8), "dev reference set"
    n = MAX_UPDATES
    hand = [_pattern([(m, 1)], n) for m in (0, 8, 4, 2, 1)] + [
        _pattern([(9, 6), (6, 6)], n),
        _pattern([(8, 10), (4, 10)], n),
        _pattern([(10, 6), (5, 6)], n, lead=[6] * 20),
    ]
    rest = random_gaits(32, np.random.default_rng(1001), n)
    return np.vstack([np.array(hand), rest]), "stand-ins (dev reference set not found)"


def timed(fn: Callable[[], int]) -> tuple[float, float, int]:
    """Runs ``fn`` (returning updates simulated); (wall seconds, CPU seconds, updates).

    Wall time uses ``time.perf_counter``; CPU time (``time.process_time``, all threads of
    this process) is less sensitive to other processes sharing the cores.
    """
    c0, t0 = time.process_time(), time.perf_counter()
    updates = fn()
    return time.perf_counter() - t0, time.process_time() - c0, updates


def native_figures(
    schedules: np.ndarray, max_updates: int, threads: int, repeats: int, copies: int = 1
) -> dict:
    """Native updates/s on one thread and on ``threads`` threads.

    ``copies`` > 1 runs that many copies of the batch per timed call, for a timing long
    enough to measure (the rate is unchanged: every copy's updates are counted).
    """
    from totter.game import rollout

    schedules = np.tile(schedules, (copies, 1))

    def run(t: int) -> Callable[[], int]:
        return lambda: int(rollout(schedules, max_updates, loop=False, threads=t).updates.sum())

    run(threads)()  # warm up (spawn state, thread start-up)
    # Alternate the two so that both see the same load from other processes.
    s1, c1, sn, u1, un = math.inf, math.inf, math.inf, 0, 0
    for _ in range(max(1, repeats)):
        t, c, u1 = timed(run(1))
        s1, c1 = min(s1, t), min(c1, c)
        t, _, un = timed(run(threads))
        sn = min(sn, t)
    return {
        "schedules": len(schedules) // copies,
        "copies_per_call": copies,
        "max_updates": max_updates,
        "updates": u1,
        "seconds_1_thread": s1,
        "updates_per_s_1_thread": u1 / s1,
        "updates_per_cpu_s_1_thread": u1 / c1,
        "seconds_all_threads": sn,
        "updates_per_s_all_threads": un / sn,
        "thread_scaling": (un / sn) / (u1 / s1),
    }


def _baseline_chunk(job: tuple[np.ndarray, int]) -> int:
    import pybox2d_qwop

    schedules, max_updates = job
    return pybox2d_qwop.run_many(schedules, max_updates)


def _baseline_warm(_: int) -> int:
    import pybox2d_qwop

    pybox2d_qwop.QwopBox2D().update(0)
    return os.getpid()


def baseline_figures(schedules: np.ndarray, max_updates: int, processes: int) -> dict:
    """pybox2d updates/s on one thread, and in ``processes`` worker processes.

    Python drives every update, and pybox2d holds the GIL, so "all cores" for the
    baseline means one process per core (started and warmed up before timing).
    """
    import pybox2d_qwop

    s1, c1, u1 = timed(lambda: pybox2d_qwop.run_many(schedules, max_updates))
    out = {
        "schedules": len(schedules),
        "max_updates": max_updates,
        "updates": u1,
        "seconds_1_thread": s1,
        "updates_per_s_1_thread": u1 / s1,
        "updates_per_cpu_s_1_thread": u1 / c1,
    }
    if processes > 1:
        jobs = [(schedules[i :: 4 * processes], max_updates) for i in range(4 * processes)]
        jobs = [j for j in jobs if len(j[0])]
        with ProcessPoolExecutor(processes) as pool:
            list(pool.map(_baseline_warm, range(processes)))
            t0 = time.perf_counter()
            un = sum(pool.map(_baseline_chunk, jobs))
            sn = time.perf_counter() - t0
        out.update(
            {
                "processes": processes,
                "seconds_all_processes": sn,
                "updates_per_s_all_processes": un / sn,
            }
        )
    return out


def run_benchmark(quick: bool = False, repeats: int | None = None) -> dict:
    """Measures every figure; returns the result dict (see the module docstring)."""
    sys.path.insert(0, str(HERE))
    try:
        import Box2D  # noqa: F401
    except ImportError:
        raise SystemExit(
            "error: the baseline needs Box2D: pip install 'box2d==2.3.10' (extra 'bench')"
        ) from None
    threads = os.cpu_count() or 1
    ref, ref_source = reference_schedules()
    rnd = random_gaits(2000, np.random.default_rng(SEED))
    if quick:
        ref, rnd = ref[:8, :120], rnd[:40, :120]
        base_ref, base_ref_updates, base_rnd = ref[:4], 60, rnd[:8]
        repeats, ref_copies = repeats or 1, 1
    else:
        base_ref, base_ref_updates, base_rnd = ref, 300, rnd[:200]
        # Most reference runs fall early: 4 copies per call make a measurable timing.
        repeats, ref_copies = repeats or 3, 4
    workloads = {
        "reference": (ref, ref_copies, base_ref, base_ref_updates),
        "random": (rnd, 1, base_rnd, rnd.shape[1]),
    }
    out: dict = {
        "quick": quick,
        "threads_all": threads,
        "repeats": repeats,
        "reference_source": ref_source,
        "python": platform.python_version(),
        "machine": platform.machine(),
        "workloads": {},
    }
    for name, (native_s, copies, base_s, base_max) in workloads.items():
        nat = native_figures(native_s, native_s.shape[1], threads, repeats, copies)
        base = baseline_figures(base_s, base_max, threads)
        out["workloads"][name] = {
            "native": nat,
            "pybox2d": base,
            "ratio_vs_baseline": nat["updates_per_s_1_thread"] / base["updates_per_s_1_thread"],
            "ratio_vs_baseline_cpu": nat["updates_per_cpu_s_1_thread"]
            / base["updates_per_cpu_s_1_thread"],
            "thread_scaling": nat["thread_scaling"],
        }
        if "updates_per_s_all_processes" in base:
            out["workloads"][name]["ratio_vs_baseline_all_cores"] = (
                nat["updates_per_s_all_threads"] / base["updates_per_s_all_processes"]
            )
    w = out["workloads"].values()
    out["ratio_vs_baseline"] = min(x["ratio_vs_baseline"] for x in w)
    out["thread_scaling"] = min(x["thread_scaling"] for x in w)
    out["ratio_vs_baseline_cpu"] = min(x["ratio_vs_baseline_cpu"] for x in w)
    out["load_average"] = os.getloadavg() if hasattr(os, "getloadavg") else None
    return out


def print_lines(res: dict) -> None:
    """Human-readable lines, one per measured figure."""
    print(
        f"threads: 1 and {res['threads_all']} (all); best of {res['repeats']}; "
        f"reference schedules: {res['reference_source']}"
        + ("; QUICK run, timings not meaningful" if res["quick"] else "")
    )
    for name, w in res["workloads"].items():
        n, b = w["native"], w["pybox2d"]
        print(
            f"{name:9s} native  1 thread : {n['updates_per_s_1_thread']:>12,.0f} updates/s "
            f"({n['updates']:,} updates, {n['schedules']} schedules"
            + (f" x{n['copies_per_call']} per call" if n["copies_per_call"] > 1 else "")
            + ")"
        )
        print(
            f"{name:9s} native  {res['threads_all']} threads: "
            f"{n['updates_per_s_all_threads']:>12,.0f} updates/s"
        )
        print(
            f"{name:9s} pybox2d 1 thread : {b['updates_per_s_1_thread']:>12,.0f} updates/s "
            f"({b['updates']:,} updates, {b['schedules']} schedules, "
            f"at most {b['max_updates']} updates each)"
        )
        if "updates_per_s_all_processes" in b:
            print(
                f"{name:9s} pybox2d {b['processes']} procs  : "
                f"{b['updates_per_s_all_processes']:>12,.0f} updates/s"
            )
        print(
            f"{name:9s} ratio native/pybox2d (1 thread): {w['ratio_vs_baseline']:.1f}x "
            f"(per CPU second {w['ratio_vs_baseline_cpu']:.1f}x); "
            f"all threads / 1 thread: {w['thread_scaling']:.2f}x"
            + (
                f"; native/pybox2d on all cores: {w['ratio_vs_baseline_all_cores']:.1f}x"
                if "ratio_vs_baseline_all_cores" in w
                else ""
            )
        )
    print(
        f"ratio_vs_baseline (lower of the two): {res['ratio_vs_baseline']:.1f}x; "
        f"thread_scaling (lower of the two): {res['thread_scaling']:.2f}x; "
        f"per CPU second: {res['ratio_vs_baseline_cpu']:.1f}x"
    )
    if res["load_average"] is not None:
        load = res["load_average"][0]
        note = " (busy machine: wall-clock figures are noisy)" if load > res["threads_all"] else ""
        print(f"load average at the end: {load:.2f} on {res['threads_all']} cores{note}")


def main(argv: Sequence[str] | None = None) -> int:
    """Command-line entry."""
    ap = argparse.ArgumentParser(description="Native engine vs pybox2d: updates per second.")
    ap.add_argument("--json", action="store_true", help="end stdout with one JSON line")
    ap.add_argument("--quick", action="store_true", help="tiny run (smoke test)")
    ap.add_argument("--repeats", type=int, default=None, help="timings per native figure")
    args = ap.parse_args(argv)
    if args.repeats is not None and args.repeats < 1:
        ap.error("--repeats must be at least 1")
    res = run_benchmark(quick=args.quick, repeats=args.repeats)
    print_lines(res)
    if args.json:
        print(json.dumps(res))
    return 0


if __name__ == "__main__":
    sys.exit(main())
