"""The issue's engine check, on three seeds (benchmarks/ga_engine_check.py prints five).

A steady-state Bitmask GA with Seeding(500, 25) and a budget of 1000 evaluations must
improve its best distance over the seeded population's best on most seeds. The best
distance is the maximum over all evaluations, so it exceeds the seeded best after 1000
evaluations exactly when some evaluation within the budget exceeds it: the test drives
the GA by ask/tell and stops a seed at its first improvement, which keeps it short.
The engine is deterministic, so each seed's outcome is fixed.
"""

import numpy as np
import pytest

from totter.evaluation import EngineEvaluator
from totter.ga import GAConfig, make_algorithm


def first_improvement(seed: int) -> int | None:
    """Budget evaluations used when the best distance first beats the seeded best."""
    config = GAConfig(representation="bitmask", init="seeded", pool=500, population=25)
    ga = make_algorithm(config, np.random.default_rng(seed), budget=1000)
    main = EngineEvaluator("bitmask", fitness="paper", max_updates=1350)
    seeding = main.variant(fitness="distance", max_updates=600)
    seeded_best = None
    while not ga.done:
        phase = ga.phase
        genomes = ga.ask()
        evals = (seeding if phase == "seeding" else main).evaluate(genomes)
        ga.tell(genomes, evals)
        if phase == "initial":
            seeded_best = max(e.distance for e in evals)
            assert ga.history.seeding.evaluations == 500
        elif phase == "evolving" and max(e.distance for e in evals) > seeded_best:
            return ga.used
    return None


@pytest.mark.slow
def test_steady_state_bitmask_seeded_ga_improves_best_distance():
    results = [first_improvement(seed) for seed in (0, 1, 2)]
    assert sum(r is not None for r in results) >= 2, results


def test_engine_runs_are_bit_for_bit_reproducible():
    def run(seed):
        config = GAConfig(representation="bitmask", init="seeded", pool=60, population=16)
        ga = make_algorithm(config, np.random.default_rng(seed), budget=60)
        return ga.run(EngineEvaluator("bitmask", max_updates=450)).to_dict()

    a, b, c = run(3), run(3), run(4)
    assert a == b
    assert a != c
