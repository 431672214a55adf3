import numpy as np
import pytest

gym = pytest.importorskip("gymnasium", reason="totter.envs needs the gym extra (gymnasium)")

from gymnasium.utils.env_checker import check_env  # noqa: E402

from totter.envs import (  # noqa: E402  (importing registers totter/QWOP-v1)
    EFFECT_MASKS,
    OBS_CLIP,
    OBS_DIM,
    OBSERVATION_NAMES,
    QWOPEnv,
    effective_mask,
    observe,
)
from totter.game import Game  # noqa: E402


def run_episode(env, seed, steps=400):
    rng = np.random.default_rng(seed)
    obs, _ = env.reset(seed=seed)
    out = [obs]
    for _ in range(steps):
        obs, _r, term, trunc, _ = env.step(int(rng.integers(env.action_space.n)))
        out.append(obs)
        if term or trunc:
            break
    return np.array(out)


def test_registered_and_made():
    env = gym.make("totter/QWOP-v1")
    assert isinstance(env.unwrapped, QWOPEnv)
    assert env.unwrapped.metadata["render_fps"] == 30
    env2 = gym.make("totter/QWOP-v1", frame_skip=3)
    assert env2.unwrapped.metadata["render_fps"] == 10


@pytest.mark.parametrize(
    "kwargs",
    [{}, {"frame_skip": 3, "action_set": "effects"}, {"reward": "score", "fall_penalty": 5.0}],
)
def test_check_env_passes(kwargs):
    env = gym.make("totter/QWOP-v1", render_mode="rgb_array", render_size=(160, 100), **kwargs)
    check_env(env.unwrapped)


def test_spaces_and_observation():
    env = QWOPEnv()
    assert env.action_space.n == 16
    assert QWOPEnv(action_set="effects").action_space.n == 9
    space = env.observation_space
    assert space.shape == (OBS_DIM,) and space.dtype == np.float32
    assert np.all(space.low == -OBS_CLIP) and np.all(space.high == OBS_CLIP)
    assert len(OBSERVATION_NAMES) == OBS_DIM == 85
    obs, info = env.reset(seed=0)
    assert obs.dtype == np.float32 and space.contains(obs)
    assert info["status"] == "running" and info["updates"] == 0
    g = Game()
    np.testing.assert_array_equal(obs, observe(g.bodies, 0).astype(np.float32))
    # Torso angle features are sin/cos of the spawn angle.
    np.testing.assert_allclose(obs[1:3], [np.sin(g.bodies[0, 2]), np.cos(g.bodies[0, 2])], 1e-6)


def test_same_seed_same_observations():
    a = run_episode(QWOPEnv(frame_skip=2), seed=3)
    b = run_episode(QWOPEnv(frame_skip=2), seed=3)
    np.testing.assert_array_equal(a, b)
    c = run_episode(QWOPEnv(frame_skip=2), seed=4)
    assert a.shape != c.shape or not np.array_equal(a, c)


def test_observation_stays_in_bounds():
    env = QWOPEnv()
    obs = run_episode(env, seed=1, steps=1500)
    assert np.all(np.abs(obs) <= OBS_CLIP) and np.all(np.isfinite(obs))


def test_step_matches_game_and_truncates_at_time_limit():
    env = QWOPEnv(frame_skip=4, max_game_seconds=1.0, reward="progress")
    env.reset(seed=0)
    g = Game()
    total = 0.0
    x0 = g.bodies[0, 0]
    for _ in range(8):
        obs, r, term, trunc, info = env.step(0)
        total += r
        if term or trunc:
            break
    g.step(0, 30)
    assert trunc and not term
    assert info["updates"] == 30  # the last step is cut short at the limit
    np.testing.assert_array_equal(obs, observe(g.bodies, 30).astype(np.float32))
    assert total == pytest.approx((g.bodies[0, 0] - x0) / 10.0, abs=1e-12)


def test_terminates_on_fall_with_penalty():
    env = QWOPEnv(fall_penalty=10.0, reward="progress")
    env.reset(seed=0)
    for _ in range(2000):
        _, r, term, trunc, info = env.step(10)  # Q+O: falls quickly
        if term or trunc:
            break
    assert term and not trunc and info["status"] == "fallen"
    assert r < -9.0


def test_velocity_reward_is_progress_per_game_second():
    a, b = QWOPEnv(frame_skip=3), QWOPEnv(frame_skip=3, reward="progress")
    a.reset(seed=0)
    b.reset(seed=0)
    for t in range(40):
        act = (t // 5) % 16
        ra, rb = a.step(act)[1], b.step(act)[1]
        assert ra == pytest.approx(rb / (3 / 30))


def test_effects_action_set_is_distinct_effects():
    assert len(set(EFFECT_MASKS)) == 9
    assert sorted({effective_mask(m) for m in range(16)}) == sorted(EFFECT_MASKS)
    env_e, env_k = QWOPEnv(action_set="effects"), QWOPEnv()
    env_e.reset()
    env_k.reset()
    for t in range(60):
        m = (t * 7) % 16
        oe = env_e.step(EFFECT_MASKS.index(effective_mask(m)))[0]
        ok = env_k.step(m)[0]
        np.testing.assert_array_equal(oe, ok)  # Q beats W and O beats P exactly


def test_render_rgb_array():
    env = QWOPEnv(render_mode="rgb_array", render_size=(200, 120))
    env.reset()
    frame = env.render()
    assert frame.shape == (120, 200, 3) and frame.dtype == np.uint8
    assert QWOPEnv().render() is None


@pytest.mark.parametrize(
    "kwargs",
    [
        {"frame_skip": 0},
        {"frame_skip": 1.5},
        {"reward": "speed"},
        {"action_set": "all"},
        {"max_game_seconds": -1.0},
        {"clock_period": 0.0},
        {"fall_penalty": float("nan")},
        {"render_mode": "human"},
    ],
)
def test_bad_options(kwargs):
    with pytest.raises(ValueError):
        QWOPEnv(**kwargs)


def test_bad_action():
    env = QWOPEnv(action_set="effects")
    env.reset()
    with pytest.raises(ValueError):
        env.step(9)


@pytest.mark.parametrize(
    "size",
    [(0, 0), (640, 0), (100_000, 100_000), (640.5, 400), ("640", 400), (640,), 640, None],
)
def test_bad_render_size_is_refused_when_made(size):
    with pytest.raises(ValueError, match="render_size"):
        QWOPEnv(render_mode="rgb_array", render_size=size)
    with pytest.raises(ValueError, match="render_size"):
        gym.make("totter/QWOP-v1", render_size=size)


def test_smallest_render_size_renders():
    env = QWOPEnv(render_mode="rgb_array", render_size=(16, 16))
    env.reset(seed=0)
    assert env.render().shape == (16, 16, 3)


def test_step_before_reset_is_an_error():
    env = QWOPEnv()
    with pytest.raises(gym.error.ResetNeeded, match="reset"):
        env.step(0)
    assert env.game.updates == 0
    env.reset(seed=0)
    env.step(0)
    assert env.game.updates == 1
