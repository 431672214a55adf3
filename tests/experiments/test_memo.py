"""The store's memo: evaluation results shared across the trials (and workers) of a run."""

import math
import sqlite3

import numpy as np

from totter.evaluation import ControllerEvaluator, EngineEvaluator, Evaluation
from totter.experiments.config import TrialConfig
from totter.experiments.runner import RecordingEvaluator, run_trial
from totter.experiments.store import STORE_NAME, Store
from totter.gaits import get_representation
from totter.gaits.keystroke import Keystroke
from totter.game import GAME_VERSION

STUDY = {"name": "m", "title": "m", "trials": 1, "seed": 0, "arms": {}, "experiments": []}
BASE = TrialConfig(population=9, pool=18, evaluations=40, seed=7)


class Counting:
    """Forward to an evaluator (``memo_key`` included) and count the genomes it gets."""

    def __init__(self, inner):
        self.inner = inner
        self.genomes = 0

    def __getattr__(self, name):
        return getattr(self.inner, name)

    def evaluate(self, genomes):
        self.genomes += len(genomes)
        return self.inner.evaluate(genomes)


def _store(path, configs):
    st = Store.create(path, GAME_VERSION, STUDY)
    st.add_trials(
        [(f"arm{i}", 0, c.seed, c.to_json()) for i, c in enumerate(configs)], GAME_VERSION
    )
    return st


def _run(st, trial_id, cfg):
    """Run a stored trial with counting evaluators: (result, {phase: engine genomes})."""
    counts = {}

    def hook(inner, phase):
        counts[phase] = Counting(inner)
        return counts[phase]

    result = run_trial(cfg, store=st, trial_id=trial_id, evaluator_hook=hook)
    return result, {phase: c.genomes for phase, c in counts.items()}


def _rows(path, trial_id):
    """A trial's stored evaluations as SQLite holds them (NaN is NULL, so == works)."""
    con = sqlite3.connect(path / STORE_NAME)
    try:
        return con.execute(
            "SELECT phase, idx, genome, status, updates, distance, game_seconds, fitness, "
            "error FROM evaluations WHERE trial_id = ? ORDER BY phase, idx",
            (trial_id,),
        ).fetchall()
    finally:
        con.close()


def _memo_rows(st):
    return st._conn.execute("SELECT count(*) FROM memo").fetchone()[0]


def test_trials_share_results_and_store_what_they_would_alone(tmp_path):
    # Same seed, representation and limits: the same seeding pool and initial population;
    # another mutation rate, so the trials part ways after that.
    other = BASE.replace(mutation_probability=0.5)
    with _store(tmp_path / "shared", [BASE, other]) as st:
        first, n_first = _run(st, 1, BASE)
        second, n_second = _run(st, 2, other)
    with _store(tmp_path / "alone", [other]) as st:
        alone, n_alone = _run(st, 1, other)
    assert first.memo_hits == 0 and n_first == {"budget": first.engine_runs - 18, "seed": 18}
    # The second trial runs the engine less: its whole pool comes from the memo.
    assert n_second["seed"] == 0 and second.memo_hits >= 18
    assert sum(n_second.values()) == second.engine_runs < sum(n_alone.values())
    assert second.engine_runs + second.memo_hits == alone.engine_runs + alone.memo_hits
    # ... and stores and reports exactly what it does without sharing.
    assert _rows(tmp_path / "shared", 2) == _rows(tmp_path / "alone", 1)
    assert second.summary() == alone.summary()
    assert second.extra["distinct_genomes"] == alone.extra["distinct_genomes"]
    assert (second.best_curve, second.mean_curve) == (alone.best_curve, alone.mean_curve)


def test_memo_hits_are_the_engines_evaluations_exactly(tmp_path):
    rep = get_representation("bitmask")
    rng = np.random.default_rng(3)
    genomes = [rep.random(rng) for _ in range(12)]
    direct = EngineEvaluator("bitmask", max_updates=600).evaluate(genomes)
    with _store(tmp_path, [BASE, BASE]) as st:
        for trial_id in (1, 2):
            inner = Counting(EngineEvaluator("bitmask", max_updates=600))
            rec = RecordingEvaluator(inner, "budget", trial_id=trial_id, store=st)
            got = rec.evaluate(genomes)
            assert got == direct  # same floats, statuses and updates; no NaN when not error
        assert inner.genomes == 0 and rec.memo_hits == len(genomes)


def test_other_time_limit_or_fitness_is_not_answered_from_the_memo(tmp_path):
    rep = get_representation("bitmask")
    rng = np.random.default_rng(4)
    genomes = [rep.random(rng) for _ in range(6)]
    base = EngineEvaluator("bitmask", max_updates=600)
    with _store(tmp_path, [BASE] * 5) as st:
        RecordingEvaluator(base, "budget", trial_id=1, store=st).evaluate(genomes)
        variants = [
            base.variant(max_updates=601),
            base.variant(fitness="distance"),
            EngineEvaluator("keystroke", max_updates=600),  # the same JSON, another decoding
        ]
        for trial_id, ev in enumerate(variants, start=2):
            inner = Counting(ev)
            rec = RecordingEvaluator(inner, "budget", trial_id=trial_id, store=st)
            assert rec.evaluate(genomes) == ev.evaluate(genomes)
            assert inner.genomes == len(genomes) and rec.memo_hits == 0
        same = Counting(base.variant())
        RecordingEvaluator(same, "budget", trial_id=5, store=st).evaluate(genomes)
        assert same.genomes == 0


def test_error_evaluations_are_not_memoised(tmp_path):
    good = get_representation("bitmask").random(np.random.default_rng(5))
    bad = ["X", "Y"]  # not bitmask letters: an error evaluation (does not decode)
    with _store(tmp_path, [BASE, BASE]) as st:
        first = RecordingEvaluator(EngineEvaluator("bitmask"), "budget", trial_id=1, store=st)
        out = first.evaluate([bad, good])
        assert out[0].status == "error" and out[1].ok
        assert _memo_rows(st) == 1 == st.memo_size()
        inner = Counting(EngineEvaluator("bitmask"))
        second = RecordingEvaluator(inner, "budget", trial_id=2, store=st)
        again = second.evaluate([bad, good])
        assert inner.genomes == 1 and second.memo_hits == 1
        assert again[1] == out[1] and again[0].error == out[0].error


class _NegativeZero:
    """An evaluator with a memo key whose results hold a negative zero."""

    representation = get_representation("bitmask")
    max_updates = 30

    def __init__(self):
        self.genomes = 0

    def memo_key(self):
        return "test|negative-zero"

    def evaluate(self, genomes):
        self.genomes += len(genomes)
        return [Evaluation(-0.0, -0.0, 1.0, "fallen", 30) for _ in genomes]


def test_negative_zero_is_not_memoised(tmp_path):
    # SQLite stores -0.0 as 0.0: a memo hit would not give the very same floats.
    with _store(tmp_path, [BASE, BASE]) as st:
        for trial_id in (1, 2):
            inner = _NegativeZero()
            out = RecordingEvaluator(inner, "budget", trial_id=trial_id, store=st).evaluate([["Q"]])
            assert inner.genomes == 1 and math.copysign(1.0, out[0].fitness) < 0
        assert _memo_rows(st) == 0


def test_memo_keys_of_evaluators():
    key = EngineEvaluator("bitmask", fitness="distance", max_updates=600).memo_key()
    assert key == f"engine|{GAME_VERSION}|bitmask|distance|600"
    assert EngineEvaluator(Keystroke()).memo_key() == f"engine|{GAME_VERSION}|keystroke|paper|1350"
    # Not covered: a customised representation, a controller, an evaluator without one.
    assert EngineEvaluator(Keystroke(release_ms=60)).memo_key() is None
    assert ControllerEvaluator("controller").memo_key() is None
    rec = RecordingEvaluator(_NegativeZero(), "budget")
    assert rec.memo_identity is None  # no store, no memo


def _letter_of(rep, mask):
    """The bitmask letter that holds ``mask``."""
    return next(c for c in rep.alphabet if int(rep.decode([c]).masks[0]) == mask)


def test_genomes_that_play_the_same_effect_share_a_memo_entry(tmp_path):
    rep = get_representation("bitmask")
    q, qw, o, op = (_letter_of(rep, m) for m in (8, 12, 2, 3))
    genome = [q, o, q, q] * 5
    same_effect = [qw, op, q, qw] * 5  # Q+W acts as Q, O+P as O
    other_effect = [q, o, q, qw] * 4 + [o, o, o, o]
    with _store(tmp_path, [BASE, BASE]) as st:
        first = RecordingEvaluator(EngineEvaluator("bitmask"), "budget", trial_id=1, store=st)
        [want] = first.evaluate([genome])
        inner = Counting(EngineEvaluator("bitmask", prefix_cache=False))
        second = RecordingEvaluator(inner, "budget", trial_id=2, store=st)
        assert second.evaluate([same_effect]) == [want]
        assert inner.genomes == 0 and second.memo_hits == 1
        second.evaluate([other_effect])
        assert inner.genomes == 1
    # And the engine agrees that they play alike.
    plain = EngineEvaluator("bitmask", prefix_cache=False)
    assert plain.evaluate([same_effect]) == [want]
    assert plain.memo_text(same_effect) == plain.memo_text(genome) != plain.memo_text(other_effect)


def test_the_effect_table_matches_the_game():
    from totter.game import EFFECTIVE_MASKS, rollout

    rows = [np.array([m, m, 9, m, 6], np.uint8) for m in range(16)]
    effects = [
        np.array([EFFECTIVE_MASKS[m], EFFECTIVE_MASKS[m], 9, EFFECTIVE_MASKS[m], 6], np.uint8)
        for m in range(16)
    ]
    a, b = rollout(rows, 300), rollout(effects, 300)
    assert a.distance.tobytes() == b.distance.tobytes() and np.array_equal(a.updates, b.updates)
    # Nine distinct effects of the sixteen key combinations (Q beats W, O beats P).
    assert len(set(EFFECTIVE_MASKS.tolist())) == 9
