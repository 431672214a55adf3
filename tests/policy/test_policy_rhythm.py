"""The rhythm recipe at smoke budgets: a linear policy is the engine's function, a window
gait holds each key over its window, the pool and the CMA-ES generations score what they
say, the stages run in order, the result is the seed's whatever the thread count, and a
resumed training ends as an uninterrupted one."""

from __future__ import annotations

import math

import numpy as np
import pytest

from totter.errors import InputError
from totter.game import Game
from totter.policy import PilotRuns, load_policy, perturbed_starts
from totter.policy.evolve import speed_score
from totter.policy.harness import run_each_on_starts
from totter.policy.network import FEATURES
from totter.policy.rhythm import (
    CLOCK_FEATURES,
    N_WEIGHTS,
    N_WINDOW_PARAMS,
    RhythmSettings,
    cma_round,
    dump_cma,
    linear_policy,
    load_cma,
    new_cma,
    pool_round,
    window_policy,
)
from totter.policy.training import TrainConfig, Trainer

SMALL = RhythmSettings(
    periods=(20.0, 30.0),
    pool=6,
    pool_starts=2,
    pool_updates=600,
    gait_generations=2,
    gait_starts=2,
    gait_updates=600,
    population=4,
    starts=2,
    check_every=2,
    max_updates=900,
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


def test_a_window_gait_holds_each_key_over_its_window_of_the_clock():
    rng = np.random.default_rng(8)
    windows = rng.random(N_WINDOW_PARAMS)
    windows[1] = 0.0  # Q never held
    windows[3] = 1.3  # W always held (lengths are clipped to the cycle)
    windows[4] += 2.0  # starts are taken modulo the cycle
    p = window_policy(windows, 24.0, 1)
    assert p.period == 24.0 and p.interval == 1
    phases = (np.arange(400) + 0.5) / 400
    x = np.zeros((len(phases), FEATURES))
    x[:, CLOCK_FEATURES[0]] = np.sin(2 * np.pi * phases)
    x[:, CLOCK_FEATURES[1]] = np.cos(2 * np.pi * phases)
    masks = p.masks(x)
    for k, bit in enumerate((8, 4, 2, 1)):  # Q, W, O, P
        start, length = windows[2 * k] % 1.0, min(windows[2 * k + 1], 1.0)
        inside = (phases - start) % 1.0
        held = (masks & bit) != 0
        clear = np.minimum(np.abs(inside - length), np.minimum(inside, 1 - inside)) > 1e-3
        np.testing.assert_array_equal(held[clear], (inside < length)[clear], err_msg=str(k))
    assert not np.any(masks & 8) and np.all(masks & 4)
    with pytest.raises(InputError, match=f"{N_WINDOW_PARAMS} parameters"):
        window_policy(windows[:-1], 24.0, 1)


def test_the_pool_keeps_the_window_gait_whose_worst_start_gets_furthest():
    s = SMALL
    starts = perturbed_starts(3, s.pool_starts)
    windows, score, played = pool_round(30.0, np.random.default_rng(2), starts, s)
    drawn = np.random.default_rng(2).random((s.pool, N_WINDOW_PARAMS))
    runs = run_each_on_starts([window_policy(w, 30.0, s.interval) for w in drawn], starts, 600)
    worst = speed_score(runs, 600).reshape(s.pool, len(starts)).min(axis=1)
    assert score == worst.max() and played == runs.updates.sum()
    np.testing.assert_array_equal(windows, drawn[int(np.argmax(worst))])


def test_a_cma_generation_scores_window_gaits_and_robust_candidates_by_speed():
    s = SMALL
    rng = np.random.default_rng(5)
    starts = perturbed_starts(9, 2)
    for windows, x0, limit in (
        (True, rng.random(N_WINDOW_PARAMS), s.gait_updates),
        (False, rng.normal(0.0, 1.0, N_WEIGHTS), s.max_updates),
    ):
        es = new_cma(x0, 0.5, s, np.random.default_rng(6), diagonal=not windows)
        twin = load_cma(dump_cma(es))
        best, mean, played = cma_round(es, 30.0, starts, s, windows)
        xs = [np.asarray(x) for x in twin.ask()]
        make = window_policy if windows else linear_policy
        runs = run_each_on_starts([make(x, 30.0, s.interval) for x in xs], starts, limit)
        scores = speed_score(runs, limit).reshape(len(xs), len(starts)).mean(axis=1)
        assert best == scores.max() and mean == pytest.approx(scores.mean())
        assert played == runs.updates.sum()
    with pytest.raises(InputError, match="CMA-ES state cannot be read"):
        load_cma(dump_cma(es)[:-7])
    with pytest.raises(InputError, match="population"):
        RhythmSettings(population=1).validate()
    with pytest.raises(InputError, match="periods"):
        RhythmSettings(periods=()).validate()
    with pytest.raises(InputError, match="gait_starts"):
        RhythmSettings(gait_starts=0).validate()
    with pytest.raises(InputError, match=r"interval must be in 2\.\.30"):
        RhythmSettings(interval=1).validate()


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
