import numpy as np
import pytest

from totter.ga import (
    DYNAMIC_ALPHA,
    DYNAMIC_MUTATION,
    GAConfig,
    LinearSchedule,
    SteadyStateGA,
    dynamic_mutation_rate,
    replacement_exponent,
    replacement_probabilities,
)


@pytest.mark.parametrize("horizon", [1000, 250, 7])
def test_dynamic_mutation_at_0_half_and_end(horizon):
    assert dynamic_mutation_rate(0, horizon) == pytest.approx(1.0)
    assert dynamic_mutation_rate(horizon / 2, horizon) == pytest.approx(0.575)
    assert dynamic_mutation_rate(horizon, horizon) == pytest.approx(0.15)
    assert DYNAMIC_MUTATION(horizon, horizon) == pytest.approx(0.15)


@pytest.mark.parametrize("horizon", [1000, 250, 7])
def test_dynamic_alpha_at_0_half_and_end(horizon):
    assert replacement_exponent(0, horizon) == pytest.approx(0.5)
    assert replacement_exponent(horizon / 2, horizon) == pytest.approx(1.25)
    assert replacement_exponent(horizon, horizon) == pytest.approx(2.0)
    assert DYNAMIC_ALPHA(0, horizon) == pytest.approx(0.5)


def test_schedule_clips_and_validates():
    s = LinearSchedule(1.0, 0.0)
    assert s(-5, 10) == 1.0 and s(20, 10) == 0.0
    with pytest.raises(ValueError, match="horizon"):
        s(1, 0)
    with pytest.raises(ValueError):
        LinearSchedule(float("nan"), 1.0)


def test_replacement_probabilities_formula():
    f = np.array([1.0, 2.0, 3.0, 4.0])
    for alpha in (0.5, 1.25, 2.0):
        w = (1 - f / 10) ** alpha
        assert np.allclose(replacement_probabilities(f, alpha), w / w.sum())
    # selection pressure rises with alpha: the worst's share grows
    p0 = replacement_probabilities(f, 0.5)
    p1 = replacement_probabilities(f, 2.0)
    assert p1[0] > p0[0] and p1[-1] < p0[-1]


def test_replacement_probabilities_edge_cases():
    assert np.allclose(replacement_probabilities(np.zeros(4), 1.0), 0.25)
    shifted = replacement_probabilities(np.array([-1.0, 0.0, 1.0]), 1.0)  # -> 0, 1, 2
    w = 1 - np.array([0.0, 1.0, 2.0]) / 3
    assert np.allclose(shifted, w / w.sum())
    assert np.allclose(replacement_probabilities(np.array([5.0]), 2.0), [1.0])
    with pytest.raises(ValueError):
        replacement_probabilities(np.array([]), 1.0)
    with pytest.raises(ValueError):
        replacement_probabilities(np.array([np.nan, 1.0]), 1.0)


def test_ga_mutation_rate_uses_the_budget_as_horizon():
    cfg = GAConfig(dynamic_mutation=True, population=10)
    ga = SteadyStateGA(cfg, np.random.default_rng(0), budget=1000)
    assert ga.mutation_rate(0) == pytest.approx(1.0)
    assert ga.mutation_rate(500) == pytest.approx(0.575)
    assert ga.mutation_rate(1000) == pytest.approx(0.15)
    static = SteadyStateGA(GAConfig(population=10), np.random.default_rng(0), budget=1000)
    assert static.mutation_rate(0) == static.mutation_rate(1000) == 0.15


def test_dynamic_mutation_is_applied_over_a_run():
    # Count mutations per step: early steps mutate ~always, late ones ~15 %.
    cfg = GAConfig(dynamic_mutation=True, population=10, crossover_probability=0.0)
    ga = SteadyStateGA(cfg, np.random.default_rng(1), budget=4010)
    rates = []
    orig = ga.mutation.__call__

    class Spy:
        def __init__(self):
            self.log = []

        def __call__(self, genome, p, rng):
            self.log.append((ga._step_t, p))
            return orig(genome, p, rng)

    ga.mutation = spy = Spy()
    ga.run(lambda_evaluator())
    ts = np.array([t for t, _ in spy.log])
    ps = np.array([p for _, p in spy.log])
    assert np.allclose(ps, 1 - 0.85 * ts / 4010)
    rates.append(ps[0])
    assert ps[0] > 0.99 and ps[-1] < 0.16


def lambda_evaluator():
    class E:
        def evaluate(self, genomes):
            return [float(len(g)) for g in genomes]

    return E()


def test_dynamic_replacement_config_and_bad_use():
    cfg = GAConfig(dynamic_replacement=True, population=10)
    ga = SteadyStateGA(cfg, np.random.default_rng(0), budget=100)
    assert ga.replacement.name == "dynamic"
    assert ga.replacement.alpha(0, 100) == 0.5 and ga.replacement.alpha(100, 100) == 2.0
    nob = SteadyStateGA(GAConfig(dynamic_mutation=True), np.random.default_rng(0))
    with pytest.raises(ValueError, match="budget"):
        nob.mutation_rate(3)
