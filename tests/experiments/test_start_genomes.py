"""A trial can start from given genomes (``start_genomes``; ``totter evolve --start-from``)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from totter.cli import app
from totter.experiments.config import ConfigError, TrialConfig
from totter.experiments.trial import run_trial

FINISHING_RUN = Path(__file__).parents[1] / "data" / "finishing-run.json"
SMALL = {
    "representation": "bitmask-duration", "fitness": "finish-time",
    "time_limit_seconds": 100.0, "evaluations": 30, "population": 6, "pool": 12,
}  # fmt: skip


def _run_genome_text() -> str:
    return json.dumps(json.loads(FINISHING_RUN.read_text())["genome"])


def test_a_finishing_run_given_to_the_trial_is_in_its_first_population():
    plain = run_trial(TrialConfig(**SMALL))
    given = run_trial(TrialConfig(**SMALL, start_genomes=(_run_genome_text(),)))
    assert plain.initial_best_fitness < given.initial_best_fitness
    assert given.best_status == "finished" and given.best_game_seconds <= 52.9 + 1e-9


def test_start_genomes_are_stored_only_when_given():
    assert "start_genomes" not in TrialConfig(**SMALL).to_dict()  # old stores keep their JSON
    cfg = TrialConfig(**SMALL, start_genomes=[_run_genome_text()])
    data = cfg.to_dict()
    assert data["start_genomes"] == [_run_genome_text()]
    assert TrialConfig.from_dict(json.loads(json.dumps(data))) == cfg


@pytest.mark.parametrize(
    ("given", "needle"),
    [
        ("[]", "must be a list"),
        ((3,), "as JSON text"),
        (("not json",), "start genome 1 is not a bitmask-duration genome"),
        (('[["Z", 100]]',), "start genome 1"),
        (('[["A", 100]]',) * 7, "7 start genomes for a population of 6"),
    ],
)
def test_bad_start_genomes_are_one_clear_error(given, needle):
    with pytest.raises(ConfigError, match=needle):
        TrialConfig(**SMALL, start_genomes=given)


def test_evolve_starts_from_a_run_file_of_its_representation(tmp_path):
    toml = tmp_path / "trial.toml"
    toml.write_text("".join(f"{k} = {json.dumps(v)}\n" for k, v in SMALL.items()))
    out = tmp_path / "best.json"
    args = ["evolve", "--config", str(toml), "--out", str(out), "--json"]
    ok = CliRunner().invoke(app, [*args, "--start-from", str(FINISHING_RUN)])
    assert ok.exit_code == 0, ok.output
    result = json.loads(ok.output.strip().splitlines()[-1])
    assert result["best_status"] == "finished" and result["initial_best_fitness"] > 200
    bad = CliRunner().invoke(
        app, ["evolve", "--out", str(tmp_path / "b.json"), "--start-from", str(FINISHING_RUN)]
    )
    assert bad.exit_code != 0 and "add --representation bitmask-duration" in bad.output
    assert not (tmp_path / "b.json").exists()
    missing = CliRunner().invoke(app, [*args, "--start-from", str(tmp_path / "none.json")])
    assert missing.exit_code != 0 and "none.json" in missing.output
