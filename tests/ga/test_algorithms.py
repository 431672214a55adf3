import json
import math
import subprocess
import sys

import numpy as np
import pytest

from totter.evaluation import Evaluation
from totter.fitness import WORST_FITNESS
from totter.ga import ALGORITHMS, GAConfig, GAConfigError, History, make_algorithm

TARGET = list("QWOPPOWQQQWWOOPPQWOPQOWPQWOP")


def score(genome):
    """Toy problem: matches with a hidden target string, minus the length difference."""
    letters = [g[0] if isinstance(g, tuple) else g for g in genome]
    matches = sum(a == b for a, b in zip(letters, TARGET, strict=False))
    return float(matches - abs(len(letters) - len(TARGET)))


class Toy:
    """A toy evaluator returning Evaluation objects (distance = fitness)."""

    def __init__(self):
        self.calls = 0
        self.batches = []

    def evaluate(self, genomes):
        self.calls += len(genomes)
        self.batches.append(len(genomes))
        return [Evaluation(score(g), score(g), 10.0, "timeout", 300) for g in genomes]

    def variant(self, *, fitness=None, max_updates=None):
        return SeedToy()


class SeedToy:
    def __init__(self):
        self.calls = 0

    def evaluate(self, genomes):
        self.calls += len(genomes)
        return [float(sum(x == "Q" for x in g)) for g in genomes]


CONFIGS = {
    "steady-state": {},
    "generational": {"elitism": 1},
    "cellular": {},
    "cellular-original": {
        "cell_update": "asynchronous",
        "cell_replacement": "better-than-both",
    },
}


def cfg(name, **kw):
    algo = name.split("-original")[0]
    return GAConfig(algorithm=algo, representation="keystroke", **{**CONFIGS[name], **kw})


def test_registry():
    # the paper's three, in order (other algorithms may be registered after them)
    assert list(ALGORITHMS)[:3] == ["steady-state", "generational", "cellular"]
    for name, cls in ALGORITHMS.items():
        assert cls.name == name


@pytest.mark.parametrize("name", list(CONFIGS))
def test_each_algorithm_improves_on_a_hidden_target(name):
    gains = []
    for seed in range(3):
        ga = make_algorithm(cfg(name), np.random.default_rng(seed), budget=1500)
        h = ga.run(Toy())
        gains.append(h.best_fitness[-1] - h.initial_best_fitness)
        assert h.best_fitness[-1] == score(h.best_genome[-1])
    assert min(gains) > 0 and np.mean(gains) >= 3


@pytest.mark.parametrize("name", list(CONFIGS))
@pytest.mark.parametrize("init", ["random", "seeded"])
def test_same_seed_same_history_bit_for_bit(name, init):
    def run(seed):
        ga = make_algorithm(
            cfg(name, init=init, pool=60, dynamic_mutation=True), np.random.default_rng(seed)
        )
        return json.dumps(ga.run(Toy(), 300).to_dict())

    a, b, c = run(7), run(7), run(8)
    assert a == b
    assert a != c


@pytest.mark.parametrize("name", list(CONFIGS))
def test_history_shape(name):
    ev = Toy()
    h = make_algorithm(cfg(name), np.random.default_rng(0), budget=101).run(ev)
    assert isinstance(h, History)
    assert len(h) == 101 == ev.calls
    assert h.evaluations == list(range(1, 102))
    assert all(b2 >= b1 for b1, b2 in zip(h.best_fitness, h.best_fitness[1:], strict=False))
    assert h.best_fitness[24] == h.initial_best_fitness == max(h.fitness[:25])
    assert h.initial_mean_fitness == pytest.approx(np.mean(h.fitness[:25]))
    assert all(m == h.initial_mean_fitness for m in h.mean_fitness[:25])
    assert h.mean_fitness[-1] == pytest.approx(np.mean(h.final_fitness))
    assert len(h.final_population) == 25
    assert h.best_distance == max(h.distance)
    assert History.from_dict(json.loads(json.dumps(h.to_dict()))).to_dict() == h.to_dict()


def test_history_mean_is_the_population_mean_after_each_step():
    ga = make_algorithm(cfg("steady-state"), np.random.default_rng(0), budget=60)
    ev = Toy()
    while not ga.done:
        g = ga.ask()
        ga.tell(g, ev.evaluate(g))
        assert ga.history.mean_fitness[-1] == pytest.approx(float(np.mean(ga.fitness)))
        assert len(ga.population) == 25


def test_on_evaluation_called_in_order_for_budget_evaluations_only():
    seen, seeds = [], []
    ga = make_algorithm(cfg("steady-state", init="seeded", pool=40), np.random.default_rng(0))
    h = ga.run(
        Toy(),
        55,
        on_evaluation=lambda i, g, e: seen.append((i, g, e.fitness)),
        on_seed_evaluation=lambda i, g, e: seeds.append(i),
    )
    assert [i for i, _, _ in seen] == list(range(55))
    assert [f for _, _, f in seen] == h.fitness
    assert seeds == list(range(40))


def test_seeding_keeps_the_best_n_of_m_and_reports_stats():
    seed_ev = SeedToy()
    ga = make_algorithm(cfg("steady-state", init="seeded", pool=100), np.random.default_rng(3))
    assert ga.phase == "seeding"
    ga.set_budget(200)
    pool = ga.ask()
    assert len(pool) == 100
    seed_fit = seed_ev.evaluate(pool)
    ga.tell(pool, seed_fit)
    assert ga.phase == "initial" and ga.used == 0
    kept = ga.ask()
    assert len(kept) == 25
    order = np.argsort(-np.array(seed_fit), kind="stable")[:25]
    assert kept == [pool[i] for i in order]
    s = ga.history.seeding
    assert (s.pool_size, s.kept, s.evaluations, s.counted) == (100, 25, 100, False)
    assert s.pool_best == max(seed_fit) and s.kept_worst == sorted(seed_fit)[-25]
    assert s.max_updates == 600


def test_seeding_evaluations_counted_or_not():
    ev = Toy()
    ga = make_algorithm(cfg("steady-state", init="seeded", pool=50), np.random.default_rng(0))
    h = ga.run(ev, 100, seed_evaluator=SeedToy())
    assert len(h) == 100 and ev.calls == 100 and h.seeding.evaluations == 50

    ev = Toy()
    ga = make_algorithm(
        cfg("steady-state", init="seeded", pool=50, seeding_counts=True), np.random.default_rng(0)
    )
    h = ga.run(ev, 100, seed_evaluator=SeedToy())
    assert len(h) == 50 and ev.calls == 50 and h.evaluations[0] == 51 and h.evaluations[-1] == 100
    assert h.seeding.counted
    with pytest.raises(GAConfigError, match="budget"):
        make_algorithm(
            cfg("steady-state", init="seeded", pool=50, seeding_counts=True),
            np.random.default_rng(0),
            budget=60,
        )


def test_seeding_needs_a_seed_evaluator():
    class Plain:
        def evaluate(self, genomes):
            return [1.0] * len(genomes)

    ga = make_algorithm(cfg("steady-state", init="seeded", pool=30), np.random.default_rng(0))
    with pytest.raises(GAConfigError, match="seed_evaluator"):
        ga.run(Plain(), 50)


def test_resume_by_replaying_stored_evaluations():
    stored = []
    ga = make_algorithm(cfg("steady-state", dynamic_mutation=True), np.random.default_rng(5))
    full = ga.run(Toy(), 200, on_evaluation=lambda i, g, e: stored.append((g, e)))

    class Replay:
        """Serves the first 120 stored evaluations, then evaluates for real."""

        def __init__(self):
            self.i = 0
            self.real = Toy()

        def evaluate(self, genomes):
            out = []
            for g in genomes:
                if self.i < 120:
                    assert g == stored[self.i][0]
                    out.append(stored[self.i][1])
                else:
                    out.append(self.real.evaluate([g])[0])
                self.i += 1
            return out

    rep = Replay()
    again = make_algorithm(
        cfg("steady-state", dynamic_mutation=True), np.random.default_rng(5)
    ).run(rep, 200)
    assert again.to_dict() == full.to_dict()
    assert rep.real.calls == 80


def test_batches_and_budget_truncation():
    ev = Toy()
    make_algorithm(cfg("steady-state"), np.random.default_rng(0), budget=30).run(ev)
    assert ev.batches == [25, 2, 2, 1]
    ev = Toy()
    make_algorithm(
        cfg("steady-state", children_per_step=8), np.random.default_rng(0), budget=50
    ).run(ev)
    assert ev.batches == [25, 8, 8, 8, 1]
    ev = Toy()
    make_algorithm(cfg("generational"), np.random.default_rng(0), budget=80).run(ev)
    assert ev.batches == [25, 24, 24, 7]  # elitism 1: 24 children per generation
    ev = Toy()
    make_algorithm(cfg("cellular"), np.random.default_rng(0), budget=60).run(ev)
    assert ev.batches == [25, 25, 10]


def test_generational_elitism_keeps_the_best():
    ga = make_algorithm(cfg("generational", elitism=2), np.random.default_rng(0), budget=500)
    ev = Toy()
    best = -math.inf
    while not ga.done:
        g = ga.ask()
        ga.tell(g, ev.evaluate(g))
        assert ga.fitness.max() >= best
        best = ga.fitness.max()
    assert ga.generation == (500 - 25) // 23


def test_generational_without_elitism_replaces_everyone():
    ga = make_algorithm(cfg("generational", elitism=0), np.random.default_rng(0), budget=75)
    ga.tell(ga.ask(), [0.0] * 25)
    kids = ga.ask()
    assert len(kids) == 25
    ga.tell(kids, [-1.0] * 25)
    assert ga.population == kids and np.all(ga.fitness == -1.0)


def test_steady_state_replaces_one_of_the_five_worst():
    ga = make_algorithm(cfg("steady-state"), np.random.default_rng(0), budget=500)
    ga.tell(ga.ask(), [float(i) for i in range(25)])
    hits = np.zeros(25, int)
    for step in range(10):
        before = ga.fitness.copy()
        kids = ga.ask()
        ga.tell(kids, [100.0 + step] * len(kids))
        changed = np.flatnonzero(ga.fitness != before)
        # each child (fitter than every original) replaces one of the 5 worst at its turn
        assert len(changed) == 2
        assert all(before[i] <= np.sort(before)[5] for i in changed)
        hits[changed] += 1
    # originals replaced once each; the best is never among the 5 worst while 6+ remain
    assert hits.sum() == 20 and hits.max() == 1 and hits[24] == 0


def test_nan_and_error_fitness_never_become_the_best():
    class Bad:
        def evaluate(self, genomes):
            return [math.nan if i % 2 else Evaluation.failure("x") for i in range(len(genomes))]

    ga = make_algorithm(cfg("steady-state"), np.random.default_rng(0), budget=40)
    h = ga.run(Bad())
    assert all(f == WORST_FITNESS for f in h.fitness)

    class Mixed:
        def evaluate(self, genomes):
            return [math.nan if i == 0 else -5.0 for i in range(len(genomes))]

    h = make_algorithm(cfg("steady-state"), np.random.default_rng(0), budget=40).run(Mixed())
    assert h.best_fitness[-1] == -5.0


def test_ask_tell_protocol_errors():
    ga = make_algorithm(cfg("steady-state"), np.random.default_rng(0))
    with pytest.raises(GAConfigError, match="budget"):
        ga.ask()
    ga.set_budget(50)
    with pytest.raises(RuntimeError, match="without a pending"):
        ga.tell([], [])
    g = ga.ask()
    with pytest.raises(RuntimeError, match="twice"):
        ga.ask()
    with pytest.raises(ValueError, match="one evaluation each"):
        ga.tell(g, [1.0])
    with pytest.raises(ValueError, match="differ"):
        ga.tell([["Q"]] * 25, [1.0] * 25)
    ga.tell(g, [1.0] * 25)
    assert ga.phase == "evolving" and ga.used == 25
    with pytest.raises(GAConfigError, match="cannot change"):
        ga.set_budget(60)


@pytest.mark.parametrize("bad", [0, 24, -5, 2.5, True, "100"])
def test_invalid_budgets(bad):
    with pytest.raises(GAConfigError, match="budget"):
        make_algorithm(cfg("steady-state"), np.random.default_rng(0), budget=bad)


def test_rng_must_be_explicit():
    with pytest.raises(TypeError, match="Generator"):
        make_algorithm(cfg("steady-state"), None, budget=100)
    a = make_algorithm(cfg("steady-state"), 3, budget=60).run(Toy())
    b = make_algorithm(cfg("steady-state"), np.random.default_rng(3), budget=60).run(Toy())
    assert a.to_dict() == b.to_dict()


def test_algorithm_config_mismatch():
    with pytest.raises(GAConfigError, match="this is the 'cellular' GA"):
        ALGORITHMS["cellular"](GAConfig(algorithm="steady-state"), np.random.default_rng(0))


def test_bitmask_duration_runs_with_creep():
    ga = make_algorithm(
        GAConfig(representation="bitmask-duration", population=10, mutation_probability=1.0),
        np.random.default_rng(0),
        budget=200,
    )
    h = ga.run(Toy())
    assert "creep" in [op.name for op in ga.mutation.operators]
    for g in h.final_population:
        ga.rep.validate(g)


def test_ga_never_imports_the_game():
    code = (
        "import sys, numpy as np, totter.ga as ga\n"
        "ga.make_algorithm(ga.GAConfig(population=4, replacement_k=2), 0, budget=10)"
        ".run(type('E', (), {'evaluate': lambda s, g: [1.0] * len(g)})())\n"
        "assert 'totter.game' not in sys.modules, 'totter.game imported'\n"
        "assert 'totter._engine' not in sys.modules\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)
