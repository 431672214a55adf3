import math

import numpy as np
import pytest

import totter.evaluation.engine as engine_mod
from totter.evaluation import EngineEvaluator, Evaluation, Evaluator
from totter.fitness import WORST_FITNESS, paper_fitness
from totter.gaits import get_representation
from totter.game import RolloutResult, rollout


def test_is_an_evaluator():
    ev = EngineEvaluator("bitmask")
    assert isinstance(ev, Evaluator)
    assert ev.max_updates == 1350 and ev.representation.name == "bitmask"


def test_batch_matches_rollout_in_order():
    rep = get_representation("bitmask")
    rng = np.random.default_rng(0)
    genomes = [rep.random(rng) for _ in range(12)]
    ev = EngineEvaluator("bitmask", max_updates=400, threads=1)
    out = ev.evaluate(genomes)
    ref = rollout([rep.decode(g).masks for g in genomes], 400)
    assert len(out) == 12
    for e, s, d, t, u in zip(
        out, ref.status, ref.distance, ref.game_seconds, ref.updates, strict=True
    ):
        assert e.status == s and e.distance == d and e.game_seconds == t and e.updates == u
        assert e.fitness == paper_fitness(d, t)
        assert e.error is None
    # order: evaluating reversed gives reversed results
    assert ev.evaluate(genomes[::-1]) == out[::-1]
    assert ev.count == 24


def test_bad_genome_becomes_error_with_worst_fitness():
    ev = EngineEvaluator("bitmask", max_updates=100)
    out = ev.evaluate([["A"] * 20, ["Z"], [], ["P"] * 20])
    assert [e.status for e in out][1:3] == ["error", "error"]
    assert out[1].fitness == WORST_FITNESS and "decode" in out[1].error
    assert math.isnan(out[1].distance)
    assert out[0].status != "error" and out[3].status != "error"


def test_nan_from_engine_is_an_error(monkeypatch):
    def fake(rows, max_updates, **kw):
        n = len(rows)
        return RolloutResult(
            status=np.array(["timeout"] * n),
            updates=np.full(n, max_updates, np.int32),
            distance=np.array([math.nan] + [1.0] * (n - 1)),
            game_seconds=np.full(n, 10.0),
        )

    monkeypatch.setattr(engine_mod, "rollout", fake)
    out = EngineEvaluator("bitmask", max_updates=300).evaluate([["A"], ["B"]])
    assert out[0].status == "error" and out[0].fitness == WORST_FITNESS
    assert out[1].status == "timeout" and out[1].fitness == 1.0


def test_keyup_keydown_intro_reaches_the_engine():
    rep = get_representation("keyup-keydown")
    genome = ["O", "Q", "+", "o", "W", "p", "+"] * 3
    s = rep.decode(genome)
    assert s.intro.size > 0
    e = EngineEvaluator(rep, max_updates=600).evaluate([genome])[0]
    ref = rollout([s.unrolled(600)], 600, loop=False)
    assert e.distance == ref.distance[0] and e.updates == ref.updates[0]


def test_long_bitmask_duration_schedule_is_truncated_not_changed():
    rep = get_representation("bitmask-duration")
    genome = rep.random(np.random.default_rng(3))
    s = rep.decode(genome)
    assert len(s) > 600
    e = EngineEvaluator(rep, max_updates=600).evaluate([genome])[0]
    ref = rollout([s.masks], 600)
    assert e.distance == ref.distance[0] and e.updates == ref.updates[0]


def test_variant_and_fitness_names():
    ev = EngineEvaluator("keystroke", fitness="paper", max_updates=1350, threads=1)
    seed = ev.variant(fitness="distance", max_updates=600)
    assert seed.fitness == "distance" and seed.max_updates == 600 and seed.threads == 1
    assert seed.representation is ev.representation
    out = seed.evaluate([["Q", "W", "O", "P"] * 5])[0]
    assert out.fitness == out.distance


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"representation": "nope"}, "unknown representation"),
        ({"representation": "bitmask", "fitness": "speed"}, "unknown fitness"),
        ({"representation": "bitmask", "max_updates": 0}, "max_updates"),
        ({"representation": "bitmask", "max_updates": 1.5}, "max_updates"),
        ({"representation": "bitmask", "threads": 0}, "threads"),
    ],
)
def test_bad_arguments(kwargs, match):
    with pytest.raises(ValueError, match=match):
        EngineEvaluator(**kwargs)


def test_evaluation_dict_round_trip_and_status_check():
    e = Evaluation.failure("boom")
    d = e.to_dict()
    assert d["distance"] is None and d["status"] == "error"
    back = Evaluation.from_dict(d)
    assert back.error == "boom" and math.isnan(back.distance) and not back.ok
    with pytest.raises(ValueError, match="unknown status"):
        Evaluation(1.0, 1.0, 1.0, "crashed", 1)


def test_rows_decoded_for_the_memo_are_reused_only_for_the_same_genome():
    rep = get_representation("bitmask")
    rng = np.random.default_rng(3)
    genomes = [rep.random(rng) for _ in range(6)]
    plain = EngineEvaluator("bitmask", max_updates=300, threads=1, prefix_cache=False)
    expected = plain.evaluate(genomes)

    ev = EngineEvaluator("bitmask", max_updates=300, threads=1, prefix_cache=False)
    for g in genomes:
        assert ev.memo_text(g) is not None
    # A genome changed in place after memo_text is evaluated as it now is.
    changed = genomes[0]
    original = list(changed)
    changed[:] = ["P"] * len(changed)
    out = ev.evaluate(genomes)
    assert out[1:] == expected[1:]
    assert out[0] == plain.evaluate([changed])[0]
    assert ev._decoded == {}  # nothing is kept past the batch
    changed[:] = original
    assert ev.evaluate([changed]) == expected[:1]
