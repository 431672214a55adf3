"""A trial's memory: estimated before it starts (evolve, experiment run and bench refuse
one over the bound with the estimate and the options that lower it), within 1.5 times of
the measured peak."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
from typer.testing import CliRunner

from totter.cli import app
from totter.experiments.config import TrialConfig
from totter.experiments.memory import MAX_TRIAL_BYTES, trial_bytes

#: Runs ``totter ARGS`` in a child and prints the child's peak resident memory in bytes.
PEAK = """
import json, resource, subprocess, sys
done = subprocess.run([sys.executable, "-m", "totter.cli", *json.loads(sys.argv[1])])
peak = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss * 1024
print(json.dumps({"code": done.returncode, "peak": peak}))
"""


def test_a_big_pools_estimate_is_within_one_and_a_half_times_its_peak(tmp_path):
    settings = {"pool": 60_000, "population": 25, "evaluations": 25, "seeding_seconds": 0.1,
                "time_limit_seconds": 0.1}  # fmt: skip
    config = tmp_path / "t.toml"
    config.write_text("[trial]\n" + "".join(f"{k} = {v}\n" for k, v in settings.items()))
    args = ["evolve", "--config", str(config), "--out", str(tmp_path / "g.json")]
    out = subprocess.run(
        [sys.executable, "-c", PEAK, json.dumps(args)], capture_output=True, text=True, timeout=300
    )
    got = json.loads(out.stdout.strip().splitlines()[-1])
    assert got["code"] == 0, out.stderr
    estimate = trial_bytes(TrialConfig(**settings))
    assert estimate / 1.5 <= got["peak"] <= estimate * 1.5, (got["peak"], estimate)


@pytest.mark.parametrize(
    ("args", "lower"),
    [
        (["evolve", "--pool", "10000000"], "--pool"),
        (["evolve", "--evaluations", "100000000", "--init", "random"], "--evaluations"),
        (["experiment", "run", "paper", "--evaluations", "20000000"], "--workers"),
        (["bench", "--gaits", "1000000", "--evaluations", "100000000"], "--gaits"),
    ],
)
def test_a_trial_over_the_bound_is_refused_before_any_work(tmp_path, args, lower):
    d = tmp_path / "d"
    extra = ["--dir", str(d)] if args[0] == "experiment" else []
    if args[0] == "evolve":
        extra = ["--out", str(tmp_path / "g.json")]
    result = CliRunner().invoke(app, [*args, *extra])
    assert result.exit_code == 2, result.output
    line = result.stderr.strip()
    assert line.startswith("error: the trial would need about") and "GiB" in line, line
    assert lower in line and len(line.splitlines()) == 1
    assert not d.exists() and not (tmp_path / "g.json").exists()
    assert trial_bytes(TrialConfig()) < MAX_TRIAL_BYTES / 50  # the paper's trial is far off
