"""Trials side by side (TrialPool): one engine call per round, each trial's bits its own."""

import threading

import pytest
from tests.experiments.runs import comparable, mixed_study

from totter.evaluation import EngineEvaluator
from totter.evaluation import batches as batches_module
from totter.evaluation.batches import evaluate_batches
from totter.evaluation.engine import reset_shared_prefix_cache
from totter.experiments import interleave
from totter.experiments.config import TrialConfig, parse_study
from totter.experiments.interleave import TrialPool
from totter.experiments.local import create_run, execute_run
from totter.experiments.recording import TrialInterruptedError
from totter.experiments.runner import run_trial
from totter.experiments.store import Store
from totter.game import default_lanes

STUDY = mixed_study(
    "side-by-side",
    evaluations=30,
    more_arms="""\
[arms.cma-controller]
algorithm = "cma-es"
representation = "controller"
init = "random"
population = 6
time_limit_seconds = 10.0
""",
    experiment_arms="""\
SS = "ss-seeded"
Cell = "cell-random"
Gen = "gen-keystroke"
CMA = "cma-controller"
""",
)


#: One trial of each GA kind (and CMA-ES on controllers), with their own seeds.
CONFIGS = [
    TrialConfig(population=8, pool=16, evaluations=40, seed=3),
    TrialConfig(population=8, evaluations=40, seed=4, init="random", representation="keystroke"),
    TrialConfig(algorithm="generational", population=8, evaluations=40, seed=5, init="random"),
    TrialConfig(algorithm="cellular", population=9, pool=18, evaluations=40, seed=6),
    TrialConfig(
        algorithm="cma-es",
        representation="controller",
        population=6,
        evaluations=30,
        seed=7,
        init="random",
        time_limit_seconds=10.0,
    ),
    # The same arm and seed as the first: twins must not share anything but results.
    TrialConfig(population=8, pool=16, evaluations=40, seed=3),
    TrialConfig(population=8, pool=16, evaluations=40, seed=8, dynamic_mutation=True),
]


def alone(cfg):
    """(phase, index, genome text, fitness, distance, seconds, status, updates) per evaluation."""
    log = []
    result = run_trial(cfg, log=log, threads=1)
    return _rows(log), result.summary()


def _rows(log):
    return [
        (phase, i, text, repr(ev.fitness), repr(ev.distance), repr(ev.game_seconds), ev.status,
         ev.updates)
        for phase, i, text, ev in log
    ]  # fmt: skip


def side_by_side(configs, slots, threads=1):
    """Run ``configs`` in one TrialPool; (rows, summary) per trial and the pool."""
    logs = [[] for _ in configs]

    def job_for(k):
        def job(hook, stopped):
            return run_trial(
                configs[k], log=logs[k], threads=threads, evaluator_hook=hook, stop=stopped
            )

        return job

    pool = TrialPool(slots=slots)
    results = pool.run([job_for(k) for k in range(len(configs))])
    return [(_rows(log), r.summary()) for log, r in zip(logs, results, strict=True)], pool


@pytest.fixture(scope="module")
def alone_runs():
    return [alone(cfg) for cfg in CONFIGS]


@pytest.mark.parametrize(("slots", "threads"), [(len(CONFIGS), 1), (3, 2), (len(CONFIGS), None)])
def test_each_trial_is_bit_identical_to_the_trial_alone(alone_runs, slots, threads):
    got, pool = side_by_side(CONFIGS, slots, threads)
    assert got == alone_runs
    # The batches really were evaluated together, several trials' per round.
    assert pool.stats.batches_per_round > 1.5
    assert pool.stats.genomes == sum(
        len([r for r in rows if r[0] in ("seed", "budget")]) for rows, _ in alone_runs
    ) - _answered_from_the_trials_cache(alone_runs)


def _answered_from_the_trials_cache(runs):
    """Evaluations a trial answered from its own cache (never sent to the evaluator)."""
    n = 0
    for rows, _ in runs:
        seen = set()
        for phase, _, text, *_ in rows:
            n += (phase, text) in seen
            seen.add((phase, text))
    return n


def test_the_comparison_catches_results_given_to_the_wrong_trial(alone_runs, monkeypatch):
    """A pool that handed one trial another's results (or genomes) would fail the test above."""
    real = batches_module.evaluate_batches

    def swapped(requests, threads=None):
        answers = real(requests, threads)
        return answers[1:] + answers[:1] if len(answers) > 1 else answers

    monkeypatch.setattr(interleave, "evaluate_batches", swapped)
    try:
        got, _ = side_by_side(CONFIGS, len(CONFIGS))
    except (ValueError, RuntimeError, IndexError):  # a batch got the wrong number of results
        return
    assert got != alone_runs


def test_a_shared_generator_would_be_caught(alone_runs):
    """Twin trials (same arm and seed) drawing from one generator would ask other genomes."""
    import numpy as np

    shared = np.random.default_rng(3)
    from totter.experiments import gaadapter

    real_default_rng = np.random.default_rng
    try:
        gaadapter.np.random.default_rng = lambda seed: shared  # one generator for all
        got, _ = side_by_side([CONFIGS[0], CONFIGS[5]], 2)
    finally:
        gaadapter.np.random.default_rng = real_default_rng
    assert got != [alone_runs[0], alone_runs[5]]
    assert alone_runs[0] == alone_runs[5]  # each twin alone: the same rows


def test_engine_batches_equal_each_evaluator_alone():
    import numpy as np

    rng = np.random.default_rng(0)
    a = EngineEvaluator("bitmask", max_updates=200, threads=1, prefix_cache=False)
    b = EngineEvaluator("keystroke", fitness="distance", max_updates=200, threads=1,
                        prefix_cache=False)  # fmt: skip
    c = EngineEvaluator("bitmask", max_updates=300, threads=1, prefix_cache=False)
    ga = [a.representation.random(rng) for _ in range(5)] + [["not a gene"]]
    gb = [b.representation.random(rng) for _ in range(4)]
    gc = [c.representation.random(rng) for _ in range(3)]
    assert a.batch_key() == b.batch_key() != c.batch_key()
    together = evaluate_batches([(a, ga), (b, gb), (c, gc)])
    assert together == [a.evaluate(ga), b.evaluate(gb), c.evaluate(gc)]
    assert together[0][-1].status == "error"
    assert a.count == 12 and b.count == 8  # each counts its own genomes
    with pytest.raises(ValueError, match="one batch_key"):
        EngineEvaluator.evaluate_batches([(a, ga), (c, gc)])


def test_an_evaluator_without_a_batch_key_is_evaluated_alone():
    calls = []

    class Toy:
        def evaluate(self, genomes):
            calls.append(list(genomes))
            return [len(g) for g in genomes]

    assert evaluate_batches([(Toy(), [[1], [1, 2]]), (Toy(), [[1, 2, 3]])]) == [[1, 2], [3]]
    assert calls == [[[1], [1, 2]], [[1, 2, 3]]]


def test_pool_order_errors_and_stop():
    class Toy:
        representation = None
        max_updates = 1

        def batch_key(self):
            return "toy"

        @classmethod
        def evaluate_batches(cls, requests):
            return [[g * 10 for g in genomes] for _, genomes in requests]

    def job_for(k, fail_at=None):
        def job(hook, stopped):
            ev = hook(Toy(), "budget")
            out = []
            for step in range(k + 1):
                if step == fail_at:
                    raise KeyError(f"trial {k}")
                out += ev.evaluate([k, step])
            return out

        return job

    got = TrialPool(slots=2).run([job_for(k) for k in range(4)])
    assert got == [[x for s in range(k + 1) for x in (10 * k, 10 * s)] for k in range(4)]
    # A trial's error reaches the caller; the others stop at their next batch.
    ended = []
    with pytest.raises(KeyError, match="trial 1"):
        TrialPool(slots=3).run(
            [job_for(3), job_for(1, fail_at=1), job_for(3)],
            on_done=lambda i, r, e: ended.append((i, type(e).__name__ if e else None)),
        )
    assert sorted(ended) == [(0, "TrialInterruptedError"), (1, "KeyError"),
                             (2, "TrialInterruptedError")]  # fmt: skip
    # A stop asked from outside interrupts every trial, and no thread is left behind.
    rounds = []
    stopped = TrialPool(slots=2, stop=lambda: rounds.append(1) or len(rounds) > 2).run(
        [job_for(9), job_for(9), job_for(9)]
    )
    assert [type(r) for r in stopped] == [TrialInterruptedError] * 2  # the third never began
    assert not [t for t in threading.enumerate() if t.name == "totter-trial"]
    with pytest.raises(ValueError, match="slots"):
        TrialPool(slots=0)


def test_the_executor_stores_the_same_with_any_trials_at_once(tmp_path):
    st = parse_study(STUDY, "side-by-side.toml")
    dumps, outcomes = [], {}
    for name, workers, at_once in (("one", 1, 1), ("four", 1, 4), ("pool", 2, 32)):
        create_run(st, tmp_path / name)
        reset_shared_prefix_cache()  # else the second run here is answered from the first's
        out = execute_run(tmp_path / name, workers=workers, progress=False, trials_at_once=at_once)
        outcomes[name] = out
        assert out.done == 8 and not out.interrupted
        with Store.open(tmp_path / name) as s:
            dumps.append(comparable(s))
    assert dumps[0] == dumps[1] == dumps[2]
    assert outcomes["pool"].lanes.games > 0 and outcomes["one"].lanes.games > 0
    # Side by side, the lock-step updates hold more games than one trial at a time.
    if default_lanes() > 1:
        assert outcomes["four"].lanes.games_per_step > outcomes["one"].lanes.games_per_step
    create_run(st, tmp_path / "bad")
    with pytest.raises(Exception, match="trials_at_once"):
        execute_run(tmp_path / "bad", workers=1, progress=False, trials_at_once=0)


def test_one_slot_runs_trials_in_the_callers_thread_with_their_own_evaluators():
    """A browser (Playwright) must be driven from the thread that started it."""

    class ThreadBound:
        representation = None
        max_updates = 1

        def __init__(self):
            self.threads = set()

        def evaluate(self, genomes):
            self.threads.add(threading.get_ident())
            return [0.0 for _ in genomes]

    class Forwarding:  # forwards attributes, as the Dask spread evaluator does
        def __init__(self, inner):
            self.inner = inner

        def __getattr__(self, name):
            return getattr(self.inner, name)

    assert batches_module.batch_key(Forwarding(EngineEvaluator("bitmask"))) is None
    made = []

    def job(hook, stopped):
        ev = ThreadBound()
        wrapped = hook(ev, "budget")
        assert wrapped is ev  # no stand-in
        for _ in range(3):
            wrapped.evaluate([1, 2])
        made.append(ev)
        return threading.get_ident()

    here = threading.get_ident()
    assert TrialPool(slots=1).run([job, job]) == [here, here]
    assert [ev.threads for ev in made] == [{here}, {here}]
    # Side by side, an evaluator that cannot share a call runs in the pool's thread.
    made.clear()

    def side(hook, stopped):
        ev = ThreadBound()
        hook(ev, "budget").evaluate([1])
        made.append(ev)

    TrialPool(slots=2).run([side, side])
    assert [ev.threads for ev in made] == [{here}, {here}]
    # One slot: a stop ends the trial at its next batch and no further trial starts.
    calls = []
    stopped = TrialPool(slots=1, stop=lambda: len(calls) >= 1).run(
        [lambda h, s: calls.append(s()), lambda h, s: calls.append(s())]
    )
    assert calls == [False] and stopped == [None]
