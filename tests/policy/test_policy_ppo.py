"""The PPO baseline: its environment, its actor as a policy file, and (with the ``rl``
extra installed) a smoke-sized training and the benchmark."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from totter.errors import InputError
from totter.game import Game
from totter.policy import FEATURES, PolicyNet
from totter.policy.ppo import PerturbedStartsEnv, PPOConfig, policy_from_layers

BENCH = Path(__file__).parents[2] / "benchmarks" / "ppo.py"
NO_RL = "the PPO baseline's extra is not installed: pip install -e '.[rl]'"


def test_the_env_sees_what_a_policy_sees():
    env = PerturbedStartsEnv(interval=3)
    obs, _ = env.reset(seed=4)
    policy = PolicyNet.random((), np.random.default_rng(0), interval=3, period=30.0)
    assert obs.shape == (FEATURES,) and obs.dtype == np.float32
    np.testing.assert_array_equal(obs, policy.features(env.game).astype(np.float32))
    for _ in range(5):
        obs, *_ = env.step(np.array([1, 0, 0, 1]))
        np.testing.assert_array_equal(obs, policy.features(env.game).astype(np.float32))


def test_a_late_change_holds_the_old_keys_one_update_as_the_judge_has_it():
    env = PerturbedStartsEnv(interval=3, max_pre_click=0, delay_prob=1.0)
    env.reset(seed=0)
    env.step(np.array([1, 0, 0, 1]))  # Q+P: late one update, then held
    env.step(np.array([1, 0, 0, 1]))  # no change: nothing late
    env.step(np.array([0, 1, 1, 0]))  # W+O: late again (never twice running)
    alone = Game(0)
    for mask in (0, 9, 9, 9, 9, 9, 9, 6, 6):
        alone.step(mask)
    np.testing.assert_array_equal(env.game.bodies, alone.bodies)
    prompt = PerturbedStartsEnv(interval=3, max_pre_click=0, delay_prob=0.0)
    prompt.reset(seed=0)
    prompt.step(np.array([1, 0, 0, 1]))
    on_time = Game(0)
    on_time.step(9, 3)
    np.testing.assert_array_equal(prompt.game.bodies, on_time.bodies)


def test_a_start_is_its_seeds_and_within_the_bound():
    def pre_clicks(seed: int) -> list[int]:
        env = PerturbedStartsEnv(max_pre_click=90)
        env.reset(seed=seed)
        out = [env.game.pre_click_updates]
        for _ in range(20):
            env.reset()
            out.append(env.game.pre_click_updates)
        return out

    a = pre_clicks(7)
    assert a == pre_clicks(7) and a != pre_clicks(8)
    assert all(0 <= n <= 90 for n in a) and len(set(a)) > 5


def test_an_episode_ends_at_a_fall_with_the_penalty_or_at_its_time_limit():
    env = PerturbedStartsEnv(interval=5, max_game_seconds=2.0, fall_penalty=7.0)
    env.reset(seed=1)
    steps, truncated = 0, False
    while not truncated:
        _, _, terminated, truncated, info = env.step(np.zeros(4, np.int64))
        assert not terminated
        steps += 1
    assert env.game.updates == 60 and steps == 12 and info["status"] == "running"
    fall = PerturbedStartsEnv(interval=5, fall_penalty=7.0)
    fall.reset(seed=1)
    for _ in range(400):
        _, reward, terminated, _, info = fall.step(np.array([1, 0, 1, 0]))
        if terminated:
            break
    assert info["status"] == "fallen" and reward < -6.0


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"interval": 0}, "interval"),
        ({"period": 0.0}, "period"),
        ({"max_game_seconds": -1.0}, "max_game_seconds"),
        ({"max_pre_click": -3}, "max_pre_click"),
        ({"delay_prob": 1.5}, "delay_prob"),
        ({"fall_penalty": float("nan")}, "fall_penalty"),
        ({"max_game_seconds": True}, "max_game_seconds"),
    ],
)
def test_bad_env_settings_are_refused(kwargs, message):
    with pytest.raises(InputError, match=message):
        PerturbedStartsEnv(**kwargs)


def test_bad_actions_are_refused():
    env = PerturbedStartsEnv()
    env.reset(seed=0)
    for action in (np.array([1, 0, 1]), np.array([2, 0, 0, 0]), 5):
        with pytest.raises(InputError, match="four 0/1 keys"):
            env.step(action)


def test_an_mlps_layers_become_the_same_policy():
    rng = np.random.default_rng(3)
    w = [rng.normal(size=(8, FEATURES)), rng.normal(size=(6, 8)), rng.normal(size=(4, 6))]
    b = [rng.normal(size=8), rng.normal(size=6), rng.normal(size=4)]
    policy = policy_from_layers(w, b, interval=5, period=30.0)
    assert policy.hidden == (8, 6) and policy.interval == 5
    x = rng.normal(size=(50, FEATURES))
    by_hand = np.tanh(np.tanh(x @ w[0].T + b[0]) @ w[1].T + b[1]) @ w[2].T + b[2]
    np.testing.assert_allclose(policy.logits(x), by_hand, rtol=1e-12, atol=1e-12)
    held = by_hand > 0
    np.testing.assert_array_equal(policy.masks(x), (held * [8, 4, 2, 1]).sum(axis=1))


def test_layers_that_do_not_chain_are_refused():
    rng = np.random.default_rng(0)
    with pytest.raises(InputError, match="take 87 inputs"):
        policy_from_layers([rng.normal(size=(4, 5))], [np.zeros(4)], interval=5, period=30.0)
    with pytest.raises(InputError, match="4 logits"):
        policy_from_layers([rng.normal(size=(3, FEATURES))], [np.zeros(3)], interval=5, period=30.0)
    with pytest.raises(InputError, match="one bias vector"):
        policy_from_layers([rng.normal(size=(4, FEATURES))], [], interval=5, period=30.0)


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("steps", 0),
        ("envs", -1),
        ("seed", -2),
        ("gamma", 1.0),
        ("hidden", ()),
        ("batch", 1.5),
        ("entropy", -0.1),
    ],
)
def test_bad_training_settings_are_refused(field, value):
    with pytest.raises(InputError, match=field):
        PPOConfig(**{field: value})


def test_without_stable_baselines_training_is_one_clear_error(monkeypatch):
    from totter.policy.ppo import train_ppo

    monkeypatch.setitem(sys.modules, "stable_baselines3", None)
    with pytest.raises(InputError, match=r"pip install -e '\.\[rl\]'"):
        train_ppo(PPOConfig(steps=8))


def test_a_tiny_training_is_its_seeds_and_its_actor_is_the_policy():
    pytest.importorskip("stable_baselines3", reason=NO_RL)
    from totter.policy.ppo import train_ppo

    config = PPOConfig(
        steps=256, envs=2, rollout_steps=64, batch=64, check_every=128, check_starts=2
    )
    policy, curve, model = train_ppo(config, threads=1)
    again, _, _ = train_ppo(config, threads=2)
    np.testing.assert_array_equal(policy.params, again.params)
    assert [p.steps for p in curve] == [128, 256]
    env = PerturbedStartsEnv()
    obs, _ = env.reset(seed=2)
    seen = []
    for _ in range(60):
        seen.append(obs)
        obs, _, term, trunc, _ = env.step(env.action_space.sample())
        if term or trunc:
            obs, _ = env.reset()
    seen = np.array(seen)
    keys, _ = model.predict(seen, deterministic=True)
    np.testing.assert_array_equal((keys * [8, 4, 2, 1]).sum(axis=1), policy.masks(seen))
    assert policy.training["steps"] == 256 and len(policy.training["curve"]) == 2


def test_the_benchmark_trains_writes_and_judges(tmp_path):
    pytest.importorskip("stable_baselines3", reason=NO_RL)
    out = tmp_path / "ppo.json"
    proc = subprocess.run(
        [sys.executable, str(BENCH), "--quick", "--out", str(out), "--json"],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    last = json.loads(proc.stdout.strip().splitlines()[-1])
    assert last["starts"] == 8 and 0.0 <= last["success_rate"] <= 1.0
    assert [p["steps"] for p in last["curve"]][-1] >= 2048
    from totter.policy import load_policy

    assert load_policy(out).training["recipe"].startswith("ppo")


def test_the_benchmark_refuses_bad_arguments():
    proc = subprocess.run(
        [sys.executable, str(BENCH), "--steps", "0"],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert proc.returncode == 2 and "steps must be" in proc.stderr, proc.stderr
