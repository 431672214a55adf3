"""The rhythm recipe at smoke budgets: a linear policy is the engine's function, the pool and
the CMA-ES generations score what they say, the stages run in order, the result is the
seed's whatever the thread count, and a resumed training ends as an uninterrupted one."""

from __future__ import annotations

import math

import numpy as np
import pytest

from totter.errors import InputError
from totter.game import Game
from totter.policy import PilotRuns, load_policy, perturbed_starts, reference_starts, run_pilots
from totter.policy.evolve import speed_score
from totter.policy.network import FEATURES
from totter.policy.rhythm import (
    CLOCK_FEATURES,
    N_WEIGHTS,
    RhythmSettings,
    cma_round,
    dump_cma,
    linear_policy,
    load_cma,
    new_cma,
    pool_round,
)
from totter.policy.training import TrainConfig, Trainer

SMALL = RhythmSettings(
    periods=(20.0, 30.0),
    pool=6,
    gait_generations=2,
    population=4,
    starts=2,
    check_every=2,
    max_updates=1800,
)


def _tiny(**kw) -> TrainConfig:
    base = dict(minutes=0.015, rhythm=SMALL, check_starts=4, threads=1)
    base.update(kw)
    return TrainConfig(**base)


def _train(config: TrainConfig, directory, stop_after: int | None = None):
    t = Trainer(config, directory)
    stages = []
    while not t.done and (stop_after is None or t.state.round < stop_after):
        stages.append(t.state.stage)
        t.step()
    return t, stages


def test_a_linear_policy_is_the_engines_function_of_its_scaled_features():
    rng = np.random.default_rng(4)
    w = rng.normal(0.0, 2.0, N_WEIGHTS)
    p = linear_policy(w, 25.0, 3)
    assert p.hidden == () and p.interval == 3 and p.period == 25.0
    np.testing.assert_array_equal(p.scale, np.full(FEATURES, 1 / math.sqrt(FEATURES)))
    g = Game()
    g.step(0b1001, 40)
    x = p.features(g)
    logits = (w[: 4 * FEATURES].reshape(4, FEATURES) @ (x / math.sqrt(FEATURES))) + w[-4:]
    np.testing.assert_allclose(p.logits(x[None])[0], logits, rtol=1e-12, atol=1e-12)
    assert p.act(g) == int(p.masks(x[None])[0])
    with pytest.raises(InputError, match=f"{N_WEIGHTS} weights"):
        linear_policy(w[:-1], 25.0, 3)


def test_speed_score_is_metres_or_the_speed_of_a_finish_and_meets_at_the_limit():
    runs = PilotRuns(
        status=np.array(["finished", "finished", "fallen", "timeout"]),
        updates=np.array([1500, 3000, 200, 3000]),
        distance=np.array([98.0, 98.2, 7.5, 60.0]),
        game_seconds=np.array([50.0, 100.0, 6.6, 100.0]),
    )
    s = speed_score(runs, max_updates=3000)
    np.testing.assert_allclose(s, [200.0, 100.0, 7.5, 60.0])


def test_the_pool_keeps_its_furthest_random_policy_from_the_reference_start():
    s = SMALL
    w, metres, played = pool_round(30.0, np.random.default_rng(2), s)
    again = np.random.default_rng(2)
    weights = again.normal(0.0, s.init_sd, (s.pool, N_WEIGHTS))
    for k in range(4):
        for f in CLOCK_FEATURES:
            weights[:, k * FEATURES + f] = again.normal(0.0, s.clock_sd, s.pool)
    runs = run_pilots(
        reference_starts(s.pool),
        policies=[linear_policy(v, 30.0, s.interval) for v in weights],
        pilot_index=np.arange(s.pool),
        max_updates=s.pool_updates,
    )
    assert metres == runs.distance.max() and 0 < played <= s.pool * s.pool_updates
    np.testing.assert_array_equal(w, weights[int(np.argmax(runs.distance))])


def test_a_cma_generation_scores_gaits_by_metres_and_robust_candidates_by_speed():
    s = SMALL
    rng = np.random.default_rng(5)
    x0 = rng.normal(0.0, 1.0, N_WEIGHTS)
    es = new_cma(x0, 0.5, s, np.random.default_rng(6))
    twin = load_cma(dump_cma(es))
    with pytest.raises(InputError, match="CMA-ES state cannot be read"):
        load_cma(dump_cma(es)[:-7])
    best, mean, played = cma_round(es, 30.0, None, s)
    xs = [np.asarray(x) for x in twin.ask()]
    runs = run_pilots(
        reference_starts(len(xs)),
        policies=[linear_policy(x, 30.0, s.interval) for x in xs],
        pilot_index=np.arange(len(xs)),
        max_updates=s.gait_updates,
    )
    assert best == runs.distance.max() and mean == pytest.approx(runs.distance.mean())
    assert played == runs.updates.sum()
    starts = perturbed_starts(9, 2)
    best, mean, _ = cma_round(es, 30.0, starts, s)
    assert best >= mean and np.isfinite(best)
    with pytest.raises(InputError, match="population"):
        RhythmSettings(population=1).validate()
    with pytest.raises(InputError, match="periods"):
        RhythmSettings(periods=()).validate()


def test_the_rhythm_stages_run_in_order_and_write_a_linear_policy(tmp_path):
    t, stages = _train(_tiny(), tmp_path / "a")
    order = ["pool", "gait", "robust"]
    assert stages[:3] == ["pool", "pool", "gait"] and stages[-1] == "robust"
    assert stages == sorted(stages, key=order.index)
    assert t.state.played >= t.config.budget
    p = load_policy(tmp_path / "a" / "policy.json")
    assert p.hidden == () and p.interval == SMALL.interval and p.period in SMALL.periods
    np.testing.assert_array_equal(p.params, t.policy.params)
    assert p.training["config"]["recipe"] == "rhythm"


def test_the_rhythm_recipe_is_the_seeds_whatever_the_threads(tmp_path):
    a, _ = _train(_tiny(threads=1), tmp_path / "t1")
    b, _ = _train(_tiny(threads=2), tmp_path / "t2")
    c, _ = _train(_tiny(threads=1, seed=2), tmp_path / "s2")
    np.testing.assert_array_equal(a.policy.params, b.policy.params)
    assert a.state.played == b.state.played and a.state.best_key == b.state.best_key
    assert not np.array_equal(a.policy.params, c.policy.params)


def test_a_rhythm_training_resumed_in_each_stage_ends_as_an_uninterrupted_one(tmp_path):
    whole, _ = _train(_tiny(), tmp_path / "whole")
    # Stopped in the pool (1), the gait stage (3) and the robust stage (5), resumed each time.
    for stop_after in (1, 3, 5):
        part, _ = _train(_tiny(), tmp_path / "part", stop_after=stop_after)
        assert part.resumed == (stop_after > 1) and not part.done
        assert part.state.round == stop_after
    resumed = Trainer(_tiny(), tmp_path / "part")
    assert resumed.resumed and resumed.state.stage == "robust"
    while not resumed.done:
        resumed.step()
    np.testing.assert_array_equal(resumed.policy.params, whole.policy.params)
    assert resumed.state.played == whole.state.played


def test_a_checkpoint_of_the_other_recipe_is_refused(tmp_path):
    _train(_tiny(), tmp_path / "a", stop_after=1)
    with pytest.raises(InputError, match="other settings"):
        Trainer(_tiny(recipe="dagger", from_runs=("tests/data/best-run.json",)), tmp_path / "a")
    with pytest.raises(InputError, match="recipe must be one of"):
        TrainConfig(recipe="ppo").validate()
    TrainConfig(expert_runs=0).validate()  # the rhythm recipe needs no expert runs
    with pytest.raises(InputError, match="expert_runs"):
        TrainConfig(recipe="dagger", expert_runs=0).validate()
