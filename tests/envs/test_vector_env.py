import numpy as np
import pytest

gym = pytest.importorskip("gymnasium", reason="totter.envs needs the gym extra (gymnasium)")

import totter.envs  # noqa: E402,F401  (registers totter/QWOP-v1)
from totter.envs import QWOPEnv, QWOPVectorEnv  # noqa: E402


def action_streams(n, steps, seed, n_actions=16):
    rng = np.random.default_rng(seed)
    # Held for a few steps at a time, so some runs survive and some fall.
    base = rng.integers(n_actions, size=(steps // 4 + 1, n))
    return np.repeat(base, 4, axis=0)[:steps]


def step_singles(kwargs, actions):
    """Step single envs with the vector's NEXT_STEP autoreset rule."""
    n = actions.shape[1]
    envs = [QWOPEnv(**kwargs) for _ in range(n)]
    obs = [e.reset(seed=i)[0] for i, e in enumerate(envs)]
    done = [False] * n
    rows = [(np.array(obs), None, None, None)]
    for t in range(actions.shape[0]):
        o, r, te, tr = [], [], [], []
        for i, e in enumerate(envs):
            if done[i]:
                oi, _ = e.reset()
                ri, tei, tri = 0.0, False, False
            else:
                oi, ri, tei, tri, _ = e.step(int(actions[t, i]))
            done[i] = tei or tri
            o.append(oi)
            r.append(ri)
            te.append(tei)
            tr.append(tri)
        rows.append((np.array(o), np.array(r), np.array(te), np.array(tr)))
    return rows


def step_vector(kwargs, actions, threads=None):
    n = actions.shape[1]
    v = QWOPVectorEnv(num_envs=n, threads=threads, **kwargs)
    obs, _ = v.reset(seed=0)
    rows = [(obs, None, None, None)]
    for t in range(actions.shape[0]):
        o, r, te, tr, _ = v.step(actions[t])
        rows.append((o, r, te, tr))
    return rows


@pytest.mark.parametrize(
    ("kwargs", "steps"),
    [
        ({"frame_skip": 2, "max_game_seconds": 4.0}, 90),
        ({"frame_skip": 3, "max_game_seconds": 3.0, "reward": "score", "fall_penalty": 2.0}, 90),
        ({"action_set": "effects", "max_game_seconds": 2.0, "clock_period": 0.7}, 240),
    ],
)
def test_vector_equals_single_envs(kwargs, steps):
    n_actions = 9 if kwargs.get("action_set") == "effects" else 16
    actions = action_streams(5, steps, seed=11, n_actions=n_actions)
    singles = step_singles(kwargs, actions)
    vec = step_vector(kwargs, actions, threads=2)
    saw_term = saw_trunc = False
    for (so, sr, ste, strn), (vo, vr, vte, vtr) in zip(singles, vec, strict=True):
        np.testing.assert_array_equal(so, vo)
        if sr is not None:
            np.testing.assert_array_equal(sr, vr)
            np.testing.assert_array_equal(ste, vte)
            np.testing.assert_array_equal(strn, vtr)
            saw_term |= bool(vte.any())
            saw_trunc |= bool(vtr.any())
    assert saw_term and saw_trunc  # both kinds of episode end (and autoresets) were covered


def test_vector_threads_do_not_matter():
    # 70 envs x 4 updates per step: enough work for the native step to use 3 threads.
    actions = action_streams(70, 30, seed=5)
    a = step_vector({"frame_skip": 4}, actions, threads=1)
    b = step_vector({"frame_skip": 4}, actions, threads=3)
    for x, y in zip(a, b, strict=True):
        for u, w in zip(x, y, strict=True):
            if u is not None:
                np.testing.assert_array_equal(u, w)


def test_make_vec_and_spaces():
    v = gym.make_vec("totter/QWOP-v1", num_envs=3, vectorization_mode="vector_entry_point")
    assert isinstance(v.unwrapped, QWOPVectorEnv)
    assert v.observation_space.shape == (3, 85)
    assert v.metadata["autoreset_mode"] == gym.vector.AutoresetMode.NEXT_STEP
    obs, infos = v.reset(seed=1)
    assert obs.dtype == np.float32 and v.observation_space.contains(obs)
    assert list(infos["status"]) == ["running"] * 3
    _o, r, te, _tr, infos = v.step(v.action_space.sample())
    assert r.shape == (3,) and te.dtype == bool and infos["updates"].tolist() == [1, 1, 1]


def test_partial_reset_and_render():
    v = QWOPVectorEnv(num_envs=2, render_mode="rgb_array", render_size=(80, 50))
    v.reset()
    v.step(np.array([3, 3]))
    _obs, infos = v.reset(options={"reset_mask": np.array([True, False])})
    assert infos["updates"].tolist() == [0, 1]
    frames = v.render()
    assert len(frames) == 2 and frames[0].shape == (50, 80, 3)


def test_vector_bad_inputs():
    with pytest.raises(ValueError):
        QWOPVectorEnv(num_envs=0)
    with pytest.raises(ValueError):
        QWOPVectorEnv(num_envs=2, frame_skip=0)
    v = QWOPVectorEnv(num_envs=2)
    v.reset()
    with pytest.raises(ValueError):
        v.step(np.array([1, 16]))
    with pytest.raises(ValueError):
        v.step(np.array([1, 2, 3]))


def test_step_before_reset_is_an_error():
    envs = QWOPVectorEnv(num_envs=3)
    with pytest.raises(gym.error.ResetNeeded, match="reset"):
        envs.step(np.zeros(3, dtype=np.int64))
    # A partial reset leaves the others never reset: still an error.
    envs.reset(options={"reset_mask": np.array([True, False, True])})
    with pytest.raises(gym.error.ResetNeeded):
        envs.step(np.zeros(3, dtype=np.int64))
    envs.reset(seed=0)
    _, _, _, _, infos = envs.step(np.zeros(3, dtype=np.int64))
    assert list(infos["updates"]) == [1, 1, 1]


@pytest.mark.parametrize("size", [(0, 0), (10_000, 400), (640, -1)])
def test_bad_render_size_is_refused_when_made(size):
    with pytest.raises(ValueError, match="render_size"):
        QWOPVectorEnv(num_envs=2, render_mode="rgb_array", render_size=size)
