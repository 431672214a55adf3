"""Every benchmark that times evaluations times fresh work, never a cache's memory.

The process-wide prefix cache keeps the runs it has seen; a pass given a cache that an
earlier pass filled answers runs without playing them. Each benchmark's passes are run
here with every engine ``rollout`` recorded (the cache it was given and what that cache
held), and each pass must use no cache, or one that was empty when the pass began and
that no other pass uses.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

import totter.evaluation.engine as engine_evaluation
from totter.evaluation import EngineEvaluator
from totter.gaits import get_representation

BENCHMARKS = Path(__file__).resolve().parents[2] / "benchmarks"


def load(name: str):
    """A benchmark script as a module (it is not a package)."""
    spec = importlib.util.spec_from_file_location(f"bench_{name}", BENCHMARKS / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


class Recorder:
    """Records each rollout's cache, and what it held, pass by pass."""

    def __init__(self, monkeypatch):
        self.passes: list[list[tuple[object, int]]] = []
        real = engine_evaluation.rollout

        def recording(schedules, *args, cache=None, **kwargs):
            if self.passes:  # only within a pass
                held = 0 if cache is None else len(cache) + cache.hits + cache.known
                self.passes[-1].append((cache, held))
            return real(schedules, *args, cache=cache, **kwargs)

        monkeypatch.setattr(engine_evaluation, "rollout", recording)

    def start(self) -> None:
        self.passes.append([])

    def check_fresh(self) -> None:
        """No cache spans two passes, and each starts its pass empty."""
        owners: dict[int, int] = {}
        for i, calls in enumerate(self.passes):
            assert calls, f"pass {i} made no rollout"
            seen = set()
            for cache, held in calls:
                if cache is None:
                    continue
                key = id(cache)
                assert owners.setdefault(key, i) == i, f"passes {owners[key]} and {i} share a cache"
                if key not in seen:
                    assert held == 0, f"pass {i} starts with a cache that holds runs"
                    seen.add(key)


@pytest.fixture
def recorder(monkeypatch):
    # A cache warmed with random gaits, as any earlier work in the process leaves it.
    rep = get_representation("bitmask")
    rng = np.random.default_rng(0)
    EngineEvaluator(rep).evaluate([rep.random(rng) for _ in range(16)])
    return Recorder(monkeypatch)


def test_ga_engine_check_seeds_do_not_share_a_cache(recorder):
    check = load("ga_engine_check")
    for seed in (0, 1):
        recorder.start()
        figures = check.run_check(seed, budget=30, pool=30, threads=1)
        assert isinstance(figures["cache_hits"], int)
    recorder.check_fresh()


def test_sprint_benchmark_ga_rows_start_from_an_empty_cache(recorder):
    sprint = load("sprint")
    name = next(iter(sprint.GA_ARMS))
    for seed in (0, 0):  # the same trial twice: the second must not be answered by the first
        recorder.start()
        sprint.ga_row(name, seed, 30, quick=True)
    recorder.check_fresh()


def test_controllers_benchmark_trials_start_from_an_empty_cache(recorder):
    controllers = load("controllers")
    arm = next(a for a, (rep, _) in controllers.ARMS.items() if "controller" not in rep)
    for _ in range(2):
        recorder.start()
        controllers.run_trial(arm, 0, 30, 30, 10, 1, max_updates=300, seeding_updates=150)
    recorder.check_fresh()


def test_paper_benchmark_engine_passes_use_no_cache(recorder, tmp_path):
    from totter.experiments.config import load_study
    from totter.experiments.runner import create_run, execute_run

    paper = load("paper")
    study = load_study("paper").with_overrides(
        trials=1, evaluations=30, pool_scale=0.05, experiments=["1"]
    )
    run = tmp_path / "run"
    create_run(study, run)
    assert execute_run(run, workers=1, progress=False).done >= 1
    recorder.start()
    paper.engine_rate(run, 40)
    assert all(cache is None for cache, _ in recorder.passes[0])
    recorder.check_fresh()
