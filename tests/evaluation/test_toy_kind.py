"""An evaluator kind is one new file: a toy one with settings of its own, written to a
temporary module as docs/architecture.md says, registered by one call, and run as a
stored trial and through ``totter evolve --config``."""

from __future__ import annotations

import json
import sys

import pytest
from typer.testing import CliRunner

from totter.cli import app
from totter.evaluation.registry import EVALUATORS, EvaluatorKind, register
from totter.experiments.config import ConfigError, TrialConfig

#: The toy kind's module: the engine's evaluations, each fitness raised by ``bonus``.
TOY_MODULE = '''
"""A toy evaluator kind: the engine's evaluations, every fitness raised by a bonus."""

import dataclasses
import math
from dataclasses import dataclass
from typing import ClassVar

from totter.evaluation.registry import engine_evaluator
from totter.experiments.tomllines import ConfigError


@dataclass(frozen=True)
class ToySettings:
    """Attributes: bonus: Added to every fitness (0 to 100)."""

    bonus: float = 0.0
    STORED_ONLY_WHEN_SET: ClassVar[tuple[str, ...]] = ("bonus",)

    def __post_init__(self):
        ok = isinstance(self.bonus, (int, float)) and not isinstance(self.bonus, bool)
        if not ok or not math.isfinite(self.bonus) or not 0 <= self.bonus <= 100:
            raise ConfigError(f"bonus must be a number in 0..100, got {self.bonus!r}", "bonus")

    def check(self, trial):
        if trial.representation.startswith("controller"):
            raise ConfigError("the toy evaluator plays gaits, not controllers")

    def describe(self, trial):
        return f"playing every genome on the toy kind, {self.bonus:g} added to each fitness"


class ToyEvaluator:
    def __init__(self, inner, bonus):
        self.inner, self.bonus = inner, bonus
        self.representation, self.max_updates = inner.representation, inner.max_updates

    def variant(self, **changes):
        return ToyEvaluator(self.inner.variant(**changes), self.bonus)

    def evaluate(self, genomes):
        return [
            dataclasses.replace(e, fitness=e.fitness + self.bonus)
            for e in self.inner.evaluate(genomes)
        ]


def make(settings, threads=1):
    return ToyEvaluator(engine_evaluator(settings, threads), settings.evaluator_settings.bonus)
'''

#: A tiny trial of the toy kind, as a TOML file would give it.
TINY = {
    "representation": "bitmask",
    "init": "random",
    "population": 6,
    "evaluations": 18,
    "time_limit_seconds": 1.0,
    "seed": 4,
}


@pytest.fixture
def toy(tmp_path, monkeypatch):
    """The toy kind, registered as ``toy`` from a module in a temporary folder."""
    (tmp_path / "toy_kind.py").write_text(TOY_MODULE)
    monkeypatch.syspath_prepend(str(tmp_path))
    register(EvaluatorKind("toy", "toy_kind:make", settings="toy_kind:ToySettings"))
    yield
    del EVALUATORS["toy"]
    sys.modules.pop("toy_kind", None)


def test_a_toy_kinds_settings_are_its_own_and_stored_beside_the_fields(toy):
    cfg = TrialConfig.from_dict({**TINY, "evaluator": "toy", "bonus": 2.5})
    assert type(cfg.evaluator_settings).__name__ == "ToySettings"
    assert cfg.evaluator_settings.bonus == 2.5
    stored = json.loads(cfg.to_json())
    assert stored["bonus"] == 2.5 and stored["page"] == "totter" and stored["url"] is None
    assert TrialConfig.from_dict(stored) == cfg
    assert "bonus" not in TrialConfig.from_dict({**TINY, "evaluator": "toy"}).to_dict()
    with pytest.raises(ConfigError, match=r"bonus must be a number in 0\.\.100"):
        TrialConfig.from_dict({**TINY, "evaluator": "toy", "bonus": -1})
    with pytest.raises(ConfigError, match="plays gaits, not controllers"):
        TrialConfig.from_dict({"evaluator": "toy", "representation": "controller"})
    with pytest.raises(ConfigError, match='bonus is a setting of evaluator = "toy"'):
        TrialConfig.from_dict({**TINY, "bonus": 1.0})
    with pytest.raises(ConfigError, match='page, url and exact are settings of evaluator = "b'):
        TrialConfig.from_dict({**TINY, "evaluator": "toy", "page": "qwop"})


def test_a_stored_trial_of_a_toy_kind_runs_and_resumes(toy, tmp_path):
    from totter.experiments.single import create_single_run, find_single_run, run_single
    from totter.experiments.trial import run_trial

    cfg = TrialConfig.from_dict({**TINY, "evaluator": "toy", "bonus": 2.5})
    trial_id = create_single_run(tmp_path / "run", cfg)
    result = run_single(tmp_path / "run", trial_id, cfg)
    engine = run_trial(TrialConfig.from_dict(TINY))
    # The bonus is a constant: the same search, every fitness 2.5 higher.
    assert result.best_fitness == pytest.approx(engine.best_fitness + 2.5)
    assert result.best_genome == engine.best_genome
    found = find_single_run(tmp_path / "run", {"bonus": 2.5})
    assert found is not None and found[1] == cfg
    with pytest.raises(ConfigError, match=r"holds a run with bonus = 2\.5, not 3\.0"):
        find_single_run(tmp_path / "run", {"bonus": 3.0})
    again = run_single(tmp_path / "run", trial_id, cfg)  # every evaluation replayed
    assert again.best_fitness == result.best_fitness


def test_totter_evolve_runs_a_toy_kind_from_its_config(toy, tmp_path):
    lines = [f"{k} = {json.dumps(v)}" for k, v in TINY.items()]
    (tmp_path / "toy.toml").write_text("\n".join([*lines, 'evaluator = "toy"', "bonus = 1.5"]))
    args = ["evolve", "--config", str(tmp_path / "toy.toml"), "--dir", str(tmp_path / "run")]
    args += ["--out", str(tmp_path / "best.json"), "--json"]
    res = CliRunner().invoke(app, args)
    assert res.exit_code == 0, res.output
    line = json.loads(res.stdout.strip().splitlines()[-1])
    assert line["evaluator"] == "toy" and "on the toy kind, 1.5 added" in res.output
    assert json.loads((tmp_path / "best.json").read_text())["config"]["bonus"] == 1.5
    again = CliRunner().invoke(app, ["evolve", "--dir", str(tmp_path / "run"), "--json"])
    assert again.exit_code == 0 and "resuming" in again.output, again.output
    assert json.loads(again.stdout.strip().splitlines()[-1])["best_fitness"] == line["best_fitness"]
    (tmp_path / "bad.toml").write_text('evaluator = "toy"\nbonus = 500\n')
    bad = CliRunner().invoke(app, ["evolve", "--config", str(tmp_path / "bad.toml")])
    assert bad.exit_code == 2 and "bad.toml:2" in bad.output and "bonus must be" in bad.output
