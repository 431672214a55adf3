"""Evolved feedback controllers against the best open-loop gait, at the same budget.

Usage::

    python benchmarks/controllers.py [--seeds 5] [--first-seed 100] [--evaluations 1000]
                                     [--pool 500] [--arms open-loop,controller-ss,controller-cma]
                                     [--threads N] [--json] [--quick]

Every arm runs one GA trial per seed with the same budget: ``--evaluations`` evaluations of
45 game seconds plus a Seeding(``--pool``, 25) pool scored over 20 game seconds (not
counted, as in the paper, and the same for every arm), population 25, fitness = distance
(the criterion compared). Arms:

- ``open-loop``: the paper's best open-loop setting, Bitmask with the steady-state GA and
  Seeding;
- ``controller-ss``: the linear feedback controller (``controller``) with the steady-state
  GA and Seeding (real-valued operators: blend / two-point crossover, Gaussian mutation);
- ``controller-cma``: the linear controller with CMA-ES (started from the best seeded
  individual);
- ``mlp-cma``: the 8-unit tanh controller (``controller-mlp``) with CMA-ES.

Seeds start at 100 by default: the controllers' defaults were chosen on seeds 0-2, so the
default figures are on seeds that took no part in that choice. For each seed the script
prints every arm's best distance in 45 game seconds (and its status; for a controller also
the distance of the same controller with its feedback cut, "clock only": every weight on a
body-state input set to 0, leaving the rhythm), then per arm the
median, mean and the number of seeds on which it beats ``open-loop``, and the best 100 m
time of any evaluation that finished. ``--json`` ends
stdout with one JSON line of the figures; ``--quick`` runs a tiny version (a smoke test:
its figures mean nothing).
"""

from __future__ import annotations

import argparse
import json
import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

#: arm name -> (representation, algorithm)
ARMS: dict[str, tuple[str, str]] = {
    "open-loop": ("bitmask", "steady-state"),
    "controller-ss": ("controller", "steady-state"),
    "controller-cma": ("controller", "cma-es"),
    "mlp-cma": ("controller-mlp", "cma-es"),
}


@dataclass
class Trial:
    """One arm's result on one seed."""

    arm: str
    seed: int
    best_distance: float
    best_status: str
    best_fitness: float
    evaluations: int
    seconds: float
    finish_times: list[float] = field(default_factory=list)
    clock_only_distance: float | None = None
    #: The best genome (for benchmarks/policies.py, which judges it on perturbed starts).
    best_genome: list[float] | None = None


def run_trial(
    arm: str,
    seed: int,
    evaluations: int,
    pool: int,
    population: int,
    threads: int | None,
    max_updates: int = 1350,
    seeding_updates: int = 600,
) -> Trial:
    """Run one GA trial of ``arm`` with ``seed``; track every evaluation's finish time."""
    from totter.evaluation import evaluator_for
    from totter.evaluation.engine import reset_shared_prefix_cache
    from totter.ga import GAConfig, make_algorithm

    representation, algorithm = ARMS[arm]
    cfg = GAConfig(
        algorithm=algorithm,
        representation=representation,
        population=population,
        init="seeded",
        pool=pool,
        seeding_max_updates=seeding_updates,
    )
    ga = make_algorithm(cfg, np.random.default_rng(seed), budget=evaluations)
    # Each trial starts from an empty process-wide prefix cache (gait arms use it; the
    # controllers' evaluator has none), so no trial is timed on runs an earlier one left.
    reset_shared_prefix_cache()
    ev = evaluator_for(representation, fitness="distance", max_updates=max_updates, threads=threads)
    finishes: list[float] = []
    best: list[Any] = [None]

    best_genome: list[Any] = [None]

    def on_eval(_i: int, g: Any, e: Any) -> None:
        if e.status == "finished":
            finishes.append(float(e.game_seconds))
        if best[0] is None or e.fitness > best[0].fitness:
            best[0] = e
            best_genome[0] = g

    t0 = time.perf_counter()
    ga.run(ev, on_evaluation=on_eval)
    wall = time.perf_counter() - t0
    b = best[0]
    clock_only = None
    if getattr(ev.representation, "real_valued", False):
        # Ablation: the best controller with its feedback cut (only the clock gene, the
        # weights on the clock inputs, the biases and any later layer kept).
        clock_only = float(
            ev.evaluate([clock_only_genome(ev.representation, best_genome[0])])[0].distance
        )
    return Trial(
        arm=arm,
        seed=seed,
        best_distance=float(b.distance),
        best_status=str(b.status),
        best_fitness=float(b.fitness),
        evaluations=evaluations,
        seconds=wall,
        finish_times=sorted(finishes),
        clock_only_distance=clock_only,
        best_genome=[float(x) for x in best_genome[0]] if clock_only is not None else None,
    )


def clock_only_genome(rep: Any, genome: list[float]) -> list[float]:
    """``genome`` with every first-layer weight on a body-state input set to 0."""
    g = np.asarray(genome, dtype=np.float64).copy()
    rows = 4 if rep.hidden == 0 else rep.hidden
    d = 85
    for r in range(rows):
        g[1 + r * d : 1 + r * d + d - 2] = 0.0
    return [float(x) for x in g]


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, default=5, help="trials per arm")
    p.add_argument("--first-seed", type=int, default=100, help="seeds first-seed, ... (100)")
    p.add_argument("--evaluations", type=int, default=1000, help="budget per trial")
    p.add_argument("--pool", type=int, default=500, help="seeding pool M (not counted)")
    p.add_argument("--population", type=int, default=25, help="population N")
    p.add_argument("--arms", default="open-loop,controller-ss,controller-cma", help="arms")
    p.add_argument("--threads", type=int, default=None, help="native threads")
    p.add_argument("--json", action="store_true", help="end with one JSON line")
    p.add_argument("--quick", action="store_true", help="tiny run (smoke test)")
    args = p.parse_args(argv)
    arms = [a.strip() for a in args.arms.split(",") if a.strip()]
    for a in arms:
        if a not in ARMS:
            p.error(f"unknown arm {a!r} (valid: {', '.join(ARMS)})")
    if "open-loop" not in arms:
        arms.insert(0, "open-loop")
    seeds, evals, pool, pop = args.seeds, args.evaluations, args.pool, args.population
    max_updates, seeding_updates = 1350, 600
    if args.quick:
        seeds, evals, pool, pop = 2, 18, 12, 6
        max_updates, seeding_updates = 150, 60
    trials: dict[str, list[Trial]] = {a: [] for a in arms}
    print(
        f"budget: {evals} evaluations of {max_updates / 30:g} game s + Seeding({pool}, {pop}) "
        f"over {seeding_updates / 30:g} s (not counted); fitness = distance; {seeds} seeds"
    )
    for seed in range(args.first_seed, args.first_seed + seeds):
        cells = []
        for arm in arms:
            t = run_trial(arm, seed, evals, pool, pop, args.threads, max_updates, seeding_updates)
            trials[arm].append(t)
            abl = (
                ""
                if t.clock_only_distance is None
                else f", clock only {t.clock_only_distance:.1f} m"
            )
            cells.append(
                f"{arm} {t.best_distance:6.1f} m ({t.best_status}{abl}, {t.seconds:.0f} s)"
            )
        print(f"seed {seed}: " + " | ".join(cells), flush=True)
    base = [t.best_distance for t in trials["open-loop"]]
    summary: dict[str, Any] = {}
    for arm in arms:
        d = np.array([t.best_distance for t in trials[arm]])
        wins = int(np.sum(d > np.array(base)))
        ties = int(np.sum(d == np.array(base)))
        times = [x for t in trials[arm] for x in t.finish_times]
        best_time = min(times) if times else math.nan
        summary[arm] = {
            "median_m": float(np.median(d)),
            "mean_m": float(np.mean(d)),
            "min_m": float(np.min(d)),
            "max_m": float(np.max(d)),
            "beats_open_loop": wins,
            "ties_open_loop": ties,
            "seeds": len(d),
            "best_100m_seconds": None if math.isnan(best_time) else best_time,
            "distances": [float(x) for x in d],
            "clock_only_distances": [t.clock_only_distance for t in trials[arm]],
        }
        vs = "" if arm == "open-loop" else f"; beats open-loop on {wins}/{len(d)} seeds"
        fin = "" if math.isnan(best_time) else f"; best 100 m time {best_time:.2f} game s"
        abl = [t.clock_only_distance for t in trials[arm] if t.clock_only_distance is not None]
        if abl:
            fin += f"; clock only: median {np.median(abl):.1f} m"
        print(
            f"{arm:<15} median {np.median(d):6.1f} m, mean {np.mean(d):6.1f} m, "
            f"range {np.min(d):.1f}-{np.max(d):.1f} m{vs}{fin}"
        )
    if args.json:
        print(
            json.dumps(
                {
                    "quick": args.quick,
                    "evaluations": evals,
                    "pool": pool,
                    "population": pop,
                    "max_updates": max_updates,
                    "arms": summary,
                }
            )
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
