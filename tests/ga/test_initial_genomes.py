"""The GA can start from given genomes: a search's run, as a Bitmask-Duration genome."""

from __future__ import annotations

import numpy as np
import pytest

from totter.ga import GAConfig, SteadyStateGA
from totter.ga.config import GAConfigError
from totter.gaits.files import load_gait, save_run


def test_a_run_file_seeds_the_initial_population(tmp_path):
    run = np.repeat(np.array([9, 6, 0, 12, 3], np.uint8), [4, 5, 3, 7, 6])
    path = save_run(tmp_path / "run.json", run)
    genome = load_gait(path).genome
    config = GAConfig(representation="bitmask-duration", population=6, init="random")
    plain = SteadyStateGA(config, 5, budget=12)
    given = SteadyStateGA(config, 5, budget=12, initial_genomes=[genome])
    a, b = plain.ask(), given.ask()
    assert b[-1] == genome and b[:-1] == a[:-1]  # the generator drew the same


def test_bad_initial_genomes_are_refused():
    config = GAConfig(
        representation="bitmask-duration", population=2, init="random", replacement_k=1
    )
    with pytest.raises(GAConfigError, match="initial genome 0"):
        SteadyStateGA(config, 1, budget=4, initial_genomes=[[("Z", 10)]])
    with pytest.raises(GAConfigError, match="3 initial genomes"):
        SteadyStateGA(config, 1, budget=4, initial_genomes=[[("A", 100)]] * 3)


def test_given_genomes_also_join_a_seeded_population(tmp_path):
    run = np.repeat(np.array([9, 6, 0, 12, 3], np.uint8), [4, 5, 3, 7, 6])
    genome = load_gait(save_run(tmp_path / "run.json", run)).genome
    config = GAConfig(
        representation="bitmask-duration", population=4, pool=8, init="seeded", replacement_k=2
    )
    ga = SteadyStateGA(config, 2, budget=20, initial_genomes=[genome])
    pool = ga.ask()  # the seeding pool: the given genome is not part of it
    ga.tell(pool, [float(i) for i in range(len(pool))])
    initial = ga.ask()
    assert len(initial) == 4 and initial[-1] == genome
    assert all(g in pool for g in initial[:-1])  # the seeding's pick, but for the last place
