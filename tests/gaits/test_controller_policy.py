"""The native policy against a Python re-implementation, the env, and itself across threads."""

import json
import math

import numpy as np
import pytest

from totter import _engine
from totter.evaluation import ControllerEvaluator, EngineEvaluator, evaluator_for
from totter.gaits import get_representation, load_gait, save_gait
from totter.gaits.controller import OBS_DIM, Controller, n_params
from totter.game import Game, rollout

STATUS = ("fallen", "finished", "timeout")


def py_logits(genome, hidden, obs):
    """The policy of the engine's policy module, written again with numpy."""
    w = np.asarray(genome[1:], dtype=np.float64)
    d = OBS_DIM
    if hidden == 0:
        weights, bias = w[: 4 * d].reshape(4, d), w[4 * d :]
        return bias + (1.0 / math.sqrt(d)) * (weights @ obs)
    h = hidden
    w1 = w[: h * d].reshape(h, d)
    b1 = w[h * d : h * d + h]
    w2 = w[h * d + h : h * d + 5 * h].reshape(4, h)
    b2 = w[h * d + 5 * h :]
    z1 = np.tanh(b1 + (1.0 / math.sqrt(d)) * (w1 @ obs))
    return b2 + (1.0 / math.sqrt(h)) * (w2 @ z1)


def py_run(genome, hidden, interval, max_updates):
    """Step totter.game.Game from Python with the same observation and policy."""
    period = _engine.policy_clock_period(float(genome[0]))
    g = Game()
    masks = []
    mask = 0
    for u in range(max_updates):
        if u % interval == 0:
            obs = _engine.observe_bodies(g.bodies, g.updates, period)
            z = py_logits(genome, hidden, obs)
            mask = sum(bit for bit, v in zip((8, 4, 2, 1), z, strict=True) if v > 0)
        g.step(mask)
        masks.append(mask)
        if g.ended:
            break
    return masks, g


def good_genomes(rep, n, seed, max_updates=400):
    """Random genomes, the ones that survive longest first (more updates to compare)."""
    rng = np.random.default_rng(seed)
    gs = [rep.random(rng) for _ in range(4 * n)]
    _, updates, _, _, _ = rep.run(gs, max_updates, threads=2)
    order = np.argsort(-updates, kind="stable")
    return [gs[i] for i in order[:n]]


@pytest.mark.parametrize(("hidden", "interval"), [(0, 1), (0, 3), (8, 1), (4, 2)])
def test_native_policy_equals_python_reimplementation(hidden, interval):
    rep = Controller(hidden=hidden, decision_interval=interval)
    max_updates = 400
    for genome in good_genomes(rep, 3, seed=hidden * 10 + interval, max_updates=max_updates):
        status, updates, dist, secs, masks = rep.run(
            [genome], max_updates, record_masks=True, threads=1
        )
        py_masks, g = py_run(genome, hidden, interval, max_updates)
        n = int(updates[0])
        assert py_masks == masks[0, :n].tolist()
        assert g.distance == dist[0] and g.game_seconds == secs[0]
        assert (STATUS[int(status[0])] == "timeout") == (not g.ended)


def test_env_observation_is_the_policy_observation():
    gym = pytest.importorskip("gymnasium", reason="the env needs the gym extra (gymnasium)")
    import totter.envs  # noqa: F401  (registers totter/QWOP-v1)

    rep = Controller(hidden=0, decision_interval=2)
    genome = good_genomes(rep, 1, seed=3)[0]
    period_s = rep.clock_period_seconds(genome)
    env = gym.make("totter/QWOP-v1", frame_skip=2, clock_period=period_s, max_game_seconds=10.0)
    obs, _ = env.reset(seed=0)
    _, updates, _dist, _, masks = rep.run([genome], 300, record_masks=True, threads=1)
    held = []
    for _ in range(150):
        z = py_logits(genome, 0, obs.astype(np.float64))
        mask = sum(bit for bit, v in zip((8, 4, 2, 1), z, strict=True) if v > 0)
        obs, _, term, trunc, _info = env.step(mask)
        held += [mask, mask]
        if term or trunc:
            break
    # float32 observations can flip a logit that is within float32 rounding of 0; the
    # test genome has no such near-ties, so the runs agree exactly.
    n = min(len(held), int(updates[0]))
    assert held[:n] == masks[0, :n].tolist()


def test_observe_matches_documented_layout():
    g = Game()
    g.step(9, 20)
    b = g.bodies
    obs = _engine.observe_bodies(b, g.updates, 15.0)  # a clock of 15 updates (0.5 s)
    assert obs.shape == (OBS_DIM,)
    assert obs[0] == pytest.approx((10.74275 - b[0, 1]) / 10)
    assert obs[3] == pytest.approx(b[0, 3] / 10)
    o = 6 + 7 * (11 - 1)  # rightFoot is part 11
    assert obs[o] == pytest.approx((b[11, 0] - b[0, 0]) / 5)
    assert obs[o + 4] == pytest.approx((b[11, 3] - b[0, 3]) / 10)
    assert obs[o + 6] == pytest.approx(b[11, 5] / 5)
    assert obs[83] == pytest.approx(math.sin(2 * math.pi * 20 / 15))
    with pytest.raises(ValueError):
        _engine.observe_bodies(np.zeros((11, 6)), 0, 30.0)


def test_threads_do_not_change_results():
    rep = get_representation("controller-mlp")
    rng = np.random.default_rng(8)
    gs = [rep.random(rng) for _ in range(13)]
    a = rep.run(gs, 500, record_masks=True, threads=1)
    b = rep.run(gs, 500, record_masks=True, threads=3)
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x, y)
    ea = ControllerEvaluator(rep, threads=1).evaluate(gs)
    eb = ControllerEvaluator(rep, threads=2).evaluate(gs)
    assert ea == eb


def test_decoded_schedule_replays_the_run(tmp_path):
    rep = get_representation("controller")
    genome = good_genomes(rep, 1, seed=5, max_updates=1350)[0]
    ev = ControllerEvaluator(rep, fitness="distance").evaluate([genome])[0]
    schedule = rep.decode(genome)
    assert len(schedule) == ev.updates
    r = rollout([schedule.for_rollout(1350)], 1350)
    assert r.distance[0] == ev.distance and int(r.updates[0]) == ev.updates
    # The engine evaluator, through decode, scores it the same.
    assert EngineEvaluator(rep, fitness="distance").evaluate([genome])[0] == ev
    path = save_gait(tmp_path / "c.json", "controller", genome, distance=ev.distance)
    obj = json.loads(path.read_text())
    assert obj["schedule"] == schedule.masks.tolist()
    gf = load_gait(path)
    assert gf.genome == genome and gf.schedule == schedule


def test_representation_validation_and_json():
    rep = get_representation("controller")
    assert rep.length == n_params(0) == _engine.policy_n_params(0) == 345
    assert get_representation("controller-mlp").length == _engine.policy_n_params(8) == 725
    g = rep.random(np.random.default_rng(0))
    assert rep.from_json(json.loads(json.dumps(rep.to_json(g)))) == g
    assert rep.from_json([0] * 345) == [0.0] * 345
    for bad in (g[:-1], [*g[:-1], "x"], [*g[:-1], math.nan], tuple(g), [*g[:-1], True]):
        with pytest.raises(ValueError):
            rep.validate(bad)
    with pytest.raises(ValueError):
        Controller(hidden=-1)
    with pytest.raises(ValueError):
        Controller(decision_interval=0)
    out = ControllerEvaluator(rep).evaluate([g, [1.0, 2.0]])
    assert out[1].status == "error" and out[0].ok
    assert isinstance(evaluator_for("controller"), ControllerEvaluator)
    assert type(evaluator_for("bitmask")) is EngineEvaluator
    with pytest.raises(ValueError):
        ControllerEvaluator("bitmask")
