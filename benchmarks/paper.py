"""Benchmark: the paper's whole study (4 experiments x 5 trials) end to end.

Usage::

    python benchmarks/paper.py [--dir DIR] [--workers N] [--trials-at-once K] [--quick]
        [--sample N] [--json]

Runs ``totter experiment run paper`` (15 distinct arms x 5 trials, 1000 evaluations each,
plus the seeding pools) into DIR (default: a temporary directory), then prints:

- the wall time, and beside it how full the engine's lock-step lanes were: the mean games
  stepped per lock-step update (each worker runs up to ``--trials-at-once`` trials side
  by side, their batches in one engine call; 1 runs them one after another);
- the evaluations per second of the study (every stored evaluation, budget
  and seeding, over the wall time; a trial answers a genome it has already evaluated from
  memory and trials share results through the store's memo, so the genomes distinct
  within their trials and the distinct runs in the memo are printed too);
- the engine's own evaluations per second alone: a random sample of the study's own stored
  genomes re-run in one batched ``rollout`` per representation on all threads, so the
  workload (gait lengths, how long runs last) is the same;
- the ratio study / engine, which shows the GA and store overhead (and the memo's gain).

``--quick`` runs a tiny version (1 trial per arm, 30 evaluations, small pools): a smoke
test whose timings mean little.
"""

from __future__ import annotations

import argparse
import json
import resource
import sys
import tempfile
import time
from pathlib import Path

import numpy as np


def machine_times() -> dict[str, int] | None:
    """The machine's CPU time counters (Linux ``/proc/stat``, in ticks), or None elsewhere."""
    try:
        with open("/proc/stat") as fh:
            fields = fh.readline().split()
    except OSError:
        return None
    if not fields or fields[0] != "cpu" or len(fields) < 9:
        return None
    names = ("user", "nice", "system", "idle", "iowait", "irq", "softirq", "steal")
    return dict(zip(names, (int(x) for x in fields[1:9]), strict=True))


def stolen_share(before: dict[str, int] | None, after: dict[str, int] | None) -> float | None:
    """Share of the machine's CPU time the hypervisor gave to other guests in between.

    On a shared virtual machine this time is neither ours nor idle: the wall time of a
    CPU-bound study grows with it, so the benchmark prints it beside the wall time.
    """
    if before is None or after is None:
        return None
    total = sum(after.values()) - sum(before.values())
    return (after["steal"] - before["steal"]) / total if total > 0 else None


def engine_rate(run_dir: Path, sample: int, seed: int = 0) -> tuple[float, float, int]:
    """Evaluations/s of the engine alone on a sample of the run's stored evaluations.

    Returns (evaluations per wall second on all threads, evaluations per CPU second on one
    thread, sample size); the CPU figure does not depend on what else the machine runs.

    The sample is drawn from both phases in proportion (budget evaluations run with the
    trial's limit, seeding ones with the seeding limit), so the workload matches the study's.
    """
    from totter.evaluation import EngineEvaluator
    from totter.experiments.store import Store
    from totter.gaits import get_representation

    groups: dict[tuple[str, int], list[str]] = {}
    with Store.open(run_dir) as store:
        for t in store.trials():
            rep = t.config["representation"]
            limits = {
                "budget": round(t.config["time_limit_seconds"] * 30),
                "seed": round(t.config["seeding_seconds"] * 30),
            }
            for r in store.evaluations(t.id):
                groups.setdefault((rep, limits[r.phase]), []).append(r.genome)
    total = sum(len(v) for v in groups.values())
    rng = np.random.default_rng(seed)
    batches = {}
    for (rep, limit), genomes in groups.items():
        k = max(1, round(sample * len(genomes) / total))
        idx = rng.choice(len(genomes), size=min(k, len(genomes)), replace=False)
        r = get_representation(rep)
        batches[(rep, limit)] = [r.from_json(json.loads(genomes[i])) for i in idx]
    n = 0
    t0 = time.perf_counter()
    for (rep, limit), genomes in batches.items():
        EngineEvaluator(rep, max_updates=limit, threads=None, prefix_cache=False).evaluate(genomes)
        n += len(genomes)
    wall_rate = n / (time.perf_counter() - t0)
    c0 = time.process_time()
    for (rep, limit), genomes in batches.items():
        EngineEvaluator(rep, max_updates=limit, threads=1, prefix_cache=False).evaluate(genomes)
    cpu_rate = n / (time.process_time() - c0)
    return wall_rate, cpu_rate, n


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dir", type=Path, default=None, help="run directory (default: temporary)")
    ap.add_argument("--workers", type=int, default=None, help="worker processes (default: all)")
    ap.add_argument(
        "--trials-at-once",
        type=int,
        default=None,
        help="trials each worker runs side by side (default: the executor's)",
    )
    ap.add_argument("--quick", action="store_true", help="tiny smoke-test version")
    ap.add_argument("--sample", type=int, default=3000, help="genomes re-run for the engine rate")
    ap.add_argument("--json", action="store_true", help="end with one JSON line")
    args = ap.parse_args(argv)

    from totter.experiments.config import load_study
    from totter.experiments.runner import create_run, default_workers, execute_run
    from totter.experiments.store import Store
    from totter.game import default_lanes

    study = load_study("paper")
    if args.quick:
        study = study.with_overrides(trials=1, evaluations=30, pool_scale=0.05)
        args.sample = min(args.sample, 200)
    tmp = None
    run_dir = args.dir
    if run_dir is None:
        tmp = tempfile.TemporaryDirectory(prefix="totter-paper-")
        run_dir = Path(tmp.name) / "run"
    workers = args.workers or default_workers()
    create_run(study, run_dir)
    cpu0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    machine0 = machine_times()
    t0 = time.perf_counter()
    at_once = {} if args.trials_at_once is None else {"trials_at_once": args.trials_at_once}
    outcome = execute_run(run_dir, workers=workers, progress=sys.stderr.isatty(), **at_once)
    wall = time.perf_counter() - t0
    stolen = stolen_share(machine0, machine_times())
    cpu1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (cpu1.ru_utime - cpu0.ru_utime) + (cpu1.ru_stime - cpu0.ru_stime)
    with Store.open(run_dir) as store:
        trials = store.trials()
        distinct = sum(
            (t.summary or {}).get("extra", {}).get("distinct_genomes", 0)
            + (t.summary or {}).get("extra", {}).get("distinct_seed_genomes", 0)
            for t in trials
        )
        shared = store.memo_size()
    study_rate = outcome.evaluations / wall
    eng_rate, eng_cpu_rate, n_sample = engine_rate(run_dir, args.sample)
    ratio = study_rate / eng_rate
    study_cpu_rate = outcome.evaluations / cpu if cpu > 0 else float("nan")
    cpu_ratio = study_cpu_rate / eng_cpu_rate
    print(
        f"paper study: {len(study.experiments)} experiments, {len(study.used_arms())} distinct "
        f"arms x {study.trials} trials = {outcome.total} trials on {workers} workers"
    )
    lanes = outcome.lanes
    width = default_lanes()
    print(
        f"wall time: {wall:.1f} s ({outcome.done}/{outcome.total} trials done); lane occupancy: "
        f"{lanes.games_per_step:.2f} games per lock-step update of up to {width} lanes "
        f"({100 * lanes.games_per_step / width:.0f}% full; {100 * lanes.occupancy:.0f}% of "
        "the lanes computed)"
    )
    if stolen is not None:
        print(
            f"CPU time stolen by the hypervisor meanwhile: {100 * stolen:.0f}% of the machine's "
            "(time the cores ran other guests; 0% on a dedicated machine)"
        )
    print(
        f"worker CPU time: {cpu:.1f} s (on {workers} otherwise idle cores: about "
        f"{cpu / workers:.1f} s of wall time)"
    )
    print(
        f"study: {outcome.evaluations} evaluations ({distinct} genomes distinct within their "
        f"trials; {shared} distinct runs shared through the store's memo) -> "
        f"{study_rate:,.0f} evaluations/s"
    )
    print(
        f"engine alone: {eng_rate:,.0f} evaluations/s ({n_sample} of the study's stored "
        "evaluations re-run, one batched rollout per representation and limit, all threads)"
    )
    print(
        "prefix caches: the study's worker processes each start with an empty one, as any "
        "run does (their hits stay in those processes); the engine-alone passes use none"
    )
    print(f"ratio study / engine alone: {ratio:.2f}")
    print(
        f"per CPU second (independent of other load): study {study_cpu_rate:,.0f} "
        f"evaluations, engine alone {eng_cpu_rate:,.0f}; ratio {cpu_ratio:.2f}"
    )
    if args.json:
        print(
            json.dumps(
                {
                    "wall_seconds": round(wall, 2),
                    "stolen_share": None if stolen is None else round(stolen, 4),
                    "worker_cpu_seconds": round(cpu, 2),
                    "trials": outcome.total,
                    "done": outcome.done,
                    "evaluations": outcome.evaluations,
                    "distinct_genomes": distinct,
                    "memo_entries": shared,
                    "evaluations_per_second": round(study_rate, 1),
                    "engine_evaluations_per_second": round(eng_rate, 1),
                    "ratio": round(ratio, 3),
                    "study_evaluations_per_cpu_second": round(study_cpu_rate, 1),
                    "engine_evaluations_per_cpu_second": round(eng_cpu_rate, 1),
                    "cpu_ratio": round(cpu_ratio, 3),
                    "workers": workers,
                    "lanes": width,
                    "games_per_lane_step": round(lanes.games_per_step, 3),
                    "lane_occupancy": round(lanes.games_per_step / width, 4),
                    "lanes_computed_busy": round(lanes.occupancy, 4),
                    "quick": bool(args.quick),
                }
            )
        )
    if tmp is not None:
        tmp.cleanup()
    return 0 if outcome.done == outcome.total else 1


if __name__ == "__main__":
    sys.exit(main())
