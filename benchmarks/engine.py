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
``--repeats`` timings, alternating them): on its default path (several games per thread
stepped in lock-step lanes, where the processor has the vector units the lane solver is
compiled for: ``totter.game.default_lanes()``, ``totter.game.lane_solver_units()``), on
8 and 4 lanes where the default is wider, and on the scalar path (every game alone,
``lanes=1``), alternated so that all see the same load (``TOTTER_VECTOR_UNITS=avx2``
times an AVX2 machine's paths on an AVX-512 one). The pybox2d baseline
(``benchmarks/pybox2d_qwop.py``, driven from Python) runs on one thread (best of
``--repeats`` timings too, each round's among the engine's, so that the ratio's two sides
see the same load), and in one process per core, on a prefix of each workload (the
reference schedules truncated to 300 updates, 4 copies per call as for the engine; the
first 200 random gaits). Every rate counts only updates actually simulated, so the rates
compare although the counts differ.

The search's path: ``continue_games`` on beam-shaped batches (``totter.search``'s beam
with its defaults: 32 games times 9 key effects, each held 5 updates, then 6 look-aheads
of 60 updates for 96 of the children), from 32 games at different points of standing
gaits, on the default path and the scalar path, one thread and all threads.

Instructions per update come from the processor's counters (``perf stat``) where the
machine exposes them, for both paths; elsewhere they are reported as unavailable.

Headline figures: ``ratio_vs_baseline`` = native one thread / pybox2d one thread and
``thread_scaling`` = native all threads / native one thread, each the *lower* of the two
workloads' values (wall clock), for the default path; ``ratio_vs_baseline_scalar`` the
same for the scalar path and ``lanes_vs_scalar`` the default path over the scalar one (one
thread); ``search_lanes_vs_scalar`` the same on the search's path.
``ratio_vs_baseline_cpu`` is the default path's ratio per CPU second, which other
processes on a shared machine disturb less. ``--json`` ends stdout with one JSON line
holding them and the raw figures. ``--quick`` runs a tiny version (a smoke test; its
timings mean little).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import subprocess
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


def best_rates(runs: dict[str, Callable[[], int]], repeats: int) -> dict[str, dict]:
    """Best-of-``repeats`` timings of every run, the runs alternated in each round.

    Returns per run: updates, best wall seconds, best CPU seconds, and their rates.
    """
    for run in runs.values():
        run()  # warm up (spawn state, thread start-up)
    best = {k: [math.inf, math.inf, 0] for k in runs}
    for _ in range(max(1, repeats)):
        for k, run in runs.items():
            t, c, u = timed(run)
            b = best[k]
            b[0], b[1], b[2] = min(b[0], t), min(b[1], c), u
    return {
        k: {
            "updates": u,
            "seconds": t,
            "cpu_seconds": c,
            "updates_per_s": u / t,
            "updates_per_cpu_s": u / c,
        }
        for k, (t, c, u) in best.items()
    }


def native_figures(
    schedules: np.ndarray,
    max_updates: int,
    threads: int,
    repeats: int,
    copies: int = 1,
    lanes: tuple[int, ...] = (1,),
    baseline: Callable[[], int] | None = None,
) -> tuple[dict[int, dict], dict | None]:
    """Native updates/s on one thread and on ``threads`` threads, per lane width.

    ``copies`` > 1 runs that many copies of the batch per timed call, for a timing long
    enough to measure (the rate is unchanged: every copy's updates are counted). Every
    width's timings alternate with the others', and with the ``baseline``'s one-thread
    run if one is given, so that all see the same load (the host's speed drifts over
    seconds: a baseline timed apart once read half its rate). Returns the figures per
    width and the baseline's timing (as :func:`best_rates` gives it), or None.
    """
    from totter.game import rollout

    schedules = np.tile(schedules, (copies, 1))

    def run(t: int, w: int) -> Callable[[], int]:
        return lambda: int(
            rollout(schedules, max_updates, loop=False, threads=t, lanes=w).updates.sum()
        )

    runs: dict = {(t, w): run(t, w) for w in lanes for t in (1, threads)}
    if baseline is not None:
        runs["baseline"] = baseline
    rates = best_rates(runs, repeats)
    out = {}
    for w in lanes:
        one, all_ = rates[(1, w)], rates[(threads, w)]
        out[w] = {
            "lanes": w,
            "schedules": len(schedules) // copies,
            "copies_per_call": copies,
            "max_updates": max_updates,
            "updates": one["updates"],
            "seconds_1_thread": one["seconds"],
            "updates_per_s_1_thread": one["updates_per_s"],
            "updates_per_cpu_s_1_thread": one["updates_per_cpu_s"],
            "seconds_all_threads": all_["seconds"],
            "updates_per_s_all_threads": all_["updates_per_s"],
            "thread_scaling": all_["updates_per_s"] / one["updates_per_s"],
        }
    return out, rates.get("baseline")


def search_figures(threads: int, repeats: int, lanes: int, quick: bool = False) -> dict:
    """The search's path: ``continue_games`` on beam-shaped batches, per lane width.

    One round is what one step of the default beam asks: 32 games times the 9 key effects
    held one segment (5 updates, with states and features), then 6 look-aheads of 60
    updates for 96 of the children (features). The start games stand at different points
    of standing two-phase gaits, as a beam's games stand at one update.
    """
    from totter.game import Game, continue_games

    width, effects, seg, ahead, looks, kept = 32, 9, 5, 60, 6, 96
    if quick:
        width, ahead, kept = 4, 12, 8
    starts = []
    for i in range(width):
        g = Game()
        period = 5 + i % 4
        for k in range(150 + 7 * i):
            g.step(9 if (k // period) % 2 == 0 else 6)
        starts.append(g)
    rng = np.random.default_rng(SEED)
    child_keys = np.repeat(np.tile(np.array([0, 8, 4, 2, 1, 9, 6, 10, 5], np.uint8), width), seg)
    child_keys = child_keys.reshape(width * effects, seg)
    child_starts = np.repeat(np.arange(width), effects)
    ahead_keys = np.repeat(
        rng.integers(0, 16, size=(kept * looks, -(-ahead // seg)), dtype=np.uint8), seg, axis=1
    )[:, :ahead]
    ahead_starts = np.repeat(np.arange(kept) % width, looks)
    begin = np.array([g.updates for g in starts], np.int64)

    def run(t: int, w: int) -> Callable[[], int]:
        def one_step() -> int:
            kids = continue_games(
                starts,
                child_keys,
                starts=child_starts,
                threads=t,
                states=True,
                features=True,
                lanes=w,
            )
            looked = continue_games(
                starts, ahead_keys, starts=ahead_starts, threads=t, features=True, lanes=w
            )
            played = kids.updates.astype(np.int64) - begin[child_starts]
            played_ahead = looked.updates.astype(np.int64) - begin[ahead_starts]
            return int(played.sum() + played_ahead.sum())

        return one_step

    widths = (1, lanes) if lanes != 1 else (1,)
    runs = {(t, w): run(t, w) for w in widths for t in (1, threads)}
    rates = best_rates(runs, repeats)
    out: dict = {
        "rows_per_step": int(len(child_keys) + len(ahead_keys)),
        "updates_per_step": rates[(1, 1)]["updates"],
        "lanes": lanes,
    }
    for w in widths:
        name = "scalar" if w == 1 else "lanes"
        out[name] = {
            "updates_per_s_1_thread": rates[(1, w)]["updates_per_s"],
            "updates_per_s_all_threads": rates[(threads, w)]["updates_per_s"],
        }
    if "lanes" in out:
        out["lanes_vs_scalar_1_thread"] = (
            out["lanes"]["updates_per_s_1_thread"] / out["scalar"]["updates_per_s_1_thread"]
        )
        out["lanes_vs_scalar_all_threads"] = (
            out["lanes"]["updates_per_s_all_threads"] / out["scalar"]["updates_per_s_all_threads"]
        )
    return out


_COUNT_SCRIPT = """
import sys
import numpy as np
from totter.game import rollout
s = np.load(sys.argv[1])
r = rollout(s, s.shape[1], loop=False, threads=1, lanes=int(sys.argv[2]))
print(int(r.updates.sum()))
"""


def instructions_per_update(schedules: np.ndarray, lanes: int) -> float | None:
    """Instructions per update of one thread from the processor's counters, or None.

    Two runs of ``perf stat``, of the batch and of its first half, and the difference of
    their counts over the difference of their updates (so start-up is not counted).
    None where ``perf`` or the counters are not available.
    """
    import tempfile

    counts = []
    with tempfile.TemporaryDirectory() as tmp:
        for part in (schedules, schedules[: len(schedules) // 2]):
            path = Path(tmp) / f"s{len(part)}.npy"
            np.save(path, part)
            cmd = ["perf", "stat", "-x,", "-e", "instructions:u", sys.executable, "-c"]
            try:
                proc = subprocess.run(
                    [*cmd, _COUNT_SCRIPT, str(path), str(lanes)],
                    capture_output=True,
                    text=True,
                    timeout=600,
                    check=False,
                    env={**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)},
                )
            except (OSError, subprocess.TimeoutExpired):
                return None
            field = [ln.split(",") for ln in proc.stderr.splitlines() if "instructions" in ln]
            if proc.returncode != 0 or not field or not field[0][0].strip().isdigit():
                return None
            counts.append((int(field[0][0]), int(proc.stdout.split()[-1])))
    (i_all, u_all), (i_half, u_half) = counts
    if u_all <= u_half:
        return None
    return (i_all - i_half) / (u_all - u_half)


def _baseline_chunk(job: tuple[np.ndarray, int]) -> int:
    import pybox2d_qwop

    schedules, max_updates = job
    return pybox2d_qwop.run_many(schedules, max_updates)


def _baseline_warm(_: int) -> int:
    import pybox2d_qwop

    pybox2d_qwop.QwopBox2D().update(0)
    return os.getpid()


def baseline_run(schedules: np.ndarray, max_updates: int) -> Callable[[], int]:
    """One timed call of the pybox2d baseline on one thread: the updates it simulated."""
    import pybox2d_qwop

    return lambda: pybox2d_qwop.run_many(schedules, max_updates)


def baseline_figures(
    schedules: np.ndarray, max_updates: int, processes: int, one: dict, repeats: int
) -> dict:
    """pybox2d updates/s on one thread (``one``: its best of ``repeats``, timed among the
    engine's runs by :func:`native_figures`), and in ``processes`` worker processes.

    Python drives every update, and pybox2d holds the GIL, so "all cores" for the
    baseline means one process per core (started and warmed up before timing).
    """
    u1, s1 = one["updates"], one["seconds"]
    out = {
        "schedules": len(schedules),
        "max_updates": max_updates,
        "repeats": max(1, repeats),
        "updates": u1,
        "seconds_1_thread": s1,
        "updates_per_s_1_thread": one["updates_per_s"],
        "updates_per_cpu_s_1_thread": one["updates_per_cpu_s"],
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
    from totter.game import default_lanes, lane_solver_units

    threads = os.cpu_count() or 1
    lanes = default_lanes()
    # The default width, 8 and 4 lanes beside it where the default is wider, and the
    # scalar path.
    widths = tuple(dict.fromkeys(w for w in (lanes, 8, 4, 1) if w <= lanes or w == 1))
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
        # The baseline's reference prefix is short too (about 5,000 updates, 0.1 s): as
        # many copies as the engine's, for a timing the host's noise does not swamp.
        "reference": (ref, ref_copies, np.tile(base_ref, (ref_copies, 1)), base_ref_updates),
        "random": (rnd, 1, base_rnd, rnd.shape[1]),
    }
    out: dict = {
        "quick": quick,
        "threads_all": threads,
        "repeats": repeats,
        "reference_source": ref_source,
        "python": platform.python_version(),
        "machine": platform.machine(),
        "lanes": lanes,
        "vector_units": lane_solver_units(),
        "load_average_start": os.getloadavg() if hasattr(os, "getloadavg") else None,
        "workloads": {},
    }
    for name, (native_s, copies, base_s, base_max) in workloads.items():
        per_width, base_one = native_figures(
            native_s,
            native_s.shape[1],
            threads,
            repeats,
            copies,
            widths,
            baseline=baseline_run(base_s, base_max),
        )
        nat, scalar = per_width[lanes], per_width[1]
        assert base_one is not None
        base = baseline_figures(base_s, base_max, threads, base_one, repeats)
        b1 = base["updates_per_s_1_thread"]
        out["workloads"][name] = {
            "native": nat,
            "native_scalar": scalar,
            "native_other_widths": {str(w): per_width[w] for w in widths if w not in (1, lanes)},
            "pybox2d": base,
            "ratio_vs_baseline": nat["updates_per_s_1_thread"] / b1,
            "ratio_vs_baseline_scalar": scalar["updates_per_s_1_thread"] / b1,
            "lanes_vs_scalar": nat["updates_per_s_1_thread"] / scalar["updates_per_s_1_thread"],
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
    out["ratio_vs_baseline_scalar"] = min(x["ratio_vs_baseline_scalar"] for x in w)
    out["lanes_vs_scalar"] = min(x["lanes_vs_scalar"] for x in w)
    out["thread_scaling"] = min(x["thread_scaling"] for x in w)
    out["ratio_vs_baseline_cpu"] = min(x["ratio_vs_baseline_cpu"] for x in w)
    out["search"] = search_figures(threads, repeats, lanes, quick)
    out["search_lanes_vs_scalar"] = out["search"].get("lanes_vs_scalar_1_thread", 1.0)
    counted = rnd[:40] if quick else rnd[:400]
    out["instructions_per_update"] = {
        str(wd): instructions_per_update(counted, wd) for wd in widths
    }
    out["load_average"] = os.getloadavg() if hasattr(os, "getloadavg") else None
    return out


def w_other(workload: dict) -> list[tuple[str, dict]]:
    """The workload's figures for lane widths other than the default and 1."""
    return list(workload.get("native_other_widths", {}).items())


def print_lines(res: dict) -> None:
    """Human-readable lines, one per measured figure."""
    print(
        f"threads: 1 and {res['threads_all']} (all); best of {res['repeats']} (the engine's "
        f"and the baseline's one-thread timings); reference schedules: "
        f"{res['reference_source']}; lane solver: {res.get('vector_units', '?')}"
        + ("; QUICK run, timings not meaningful" if res["quick"] else "")
    )
    lanes = res["lanes"]
    for name, w in res["workloads"].items():
        n, sc, b = w["native"], w["native_scalar"], w["pybox2d"]
        others = [(f"lanes {width}", x) for width, x in w_other(w)]
        paths = [(f"lanes {lanes}", n), *others] + ([("scalar", sc)] if lanes != 1 else [])
        for label, x in paths:
            print(
                f"{name:9s} native {label:8s} 1 thread : "
                f"{x['updates_per_s_1_thread']:>12,.0f} updates/s "
                f"({x['updates']:,} updates, {x['schedules']} schedules"
                + (f" x{x['copies_per_call']} per call" if x["copies_per_call"] > 1 else "")
                + ")"
            )
            print(
                f"{name:9s} native {label:8s} {res['threads_all']} threads: "
                f"{x['updates_per_s_all_threads']:>12,.0f} updates/s"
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
            f"(scalar path {w['ratio_vs_baseline_scalar']:.1f}x; lanes/scalar "
            f"{w['lanes_vs_scalar']:.2f}x; per CPU second {w['ratio_vs_baseline_cpu']:.1f}x); "
            f"all threads / 1 thread: {w['thread_scaling']:.2f}x"
            + (
                f"; native/pybox2d on all cores: {w['ratio_vs_baseline_all_cores']:.1f}x"
                if "ratio_vs_baseline_all_cores" in w
                else ""
            )
        )
    sr = res["search"]
    for label in ("lanes", "scalar"):
        if label in sr:
            x = sr[label]
            print(
                f"search    continue_games {label:6s}: "
                f"{x['updates_per_s_1_thread']:>12,.0f} updates/s 1 thread, "
                f"{x['updates_per_s_all_threads']:>12,.0f} on {res['threads_all']} "
                f"({sr['rows_per_step']} rows, {sr['updates_per_step']:,} updates per beam step)"
            )
    if "lanes_vs_scalar_1_thread" in sr:
        print(
            f"search    lanes/scalar: {sr['lanes_vs_scalar_1_thread']:.2f}x (1 thread), "
            f"{sr['lanes_vs_scalar_all_threads']:.2f}x ({res['threads_all']} threads)"
        )
    ipu = res["instructions_per_update"]
    print(
        "instructions per update: "
        + ", ".join(
            f"{'scalar' if wd == '1' else 'lanes ' + wd} "
            + ("not available (no processor counters)" if v is None else f"{v:,.0f}")
            for wd, v in ipu.items()
        )
    )
    print(
        f"ratio_vs_baseline (lower of the two): {res['ratio_vs_baseline']:.1f}x "
        f"(scalar path {res['ratio_vs_baseline_scalar']:.1f}x, lanes/scalar "
        f"{res['lanes_vs_scalar']:.2f}x); "
        f"thread_scaling (lower of the two): {res['thread_scaling']:.2f}x; "
        f"per CPU second: {res['ratio_vs_baseline_cpu']:.1f}x"
    )
    if res["load_average"] is not None:
        load = res["load_average"][0]
        note = " (busy machine: wall-clock figures are noisy)" if load > res["threads_all"] else ""
        start = res["load_average_start"][0]
        print(
            f"load average at the start {start:.2f}, at the end: {load:.2f} "
            f"on {res['threads_all']} cores{note}"
        )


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
