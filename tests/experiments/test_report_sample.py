"""Reports honest about their sample: sigma undefined below 2 trials, findings judged at a
stated alpha, and the text giving the run's real trial count."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from tests.experiments.test_report import make_store

from totter.experiments.findings import ALPHA, judge, mean_p, spread_p
from totter.experiments.report import build_report, write_report
from totter.experiments.statistics import ArmStats


def arm(label, best):
    best = np.asarray(best, dtype=float)
    n = len(best)
    return ArmStats(
        label, label, n, n, best, best / 2, np.ones(n), np.zeros((n, 0)), 0.0, 0.0, 0.0, 0.0
    )


def test_sigma_is_undefined_for_one_trial():
    assert math.isnan(arm("a", [3.0]).sigma_mbf)
    assert arm("a", [3.0, 5.0]).sigma_mbf == pytest.approx(math.sqrt(2))


def test_one_trial_report_says_na_and_judges_nothing(tmp_path):
    run = make_store(tmp_path, trials=1)
    rep, out = write_report(run)
    assert all(f.verdict == "not judged (1 trial)" for f in rep.findings), rep.findings
    md = (out / "report.md").read_text()
    table = md.split("## Experiment 1")[1].split("##")[0]
    keystroke = next(line for line in table.splitlines() if line.startswith("| Keystroke"))
    assert "| n/a |" in keystroke  # sigma_MBF
    assert (
        json.loads((out / "report.json").read_text())["experiments"]["1"]["Keystroke"]["sigma_MBF"]
        is None
    )
    checklist = md.split("## The paper's findings, checked")[1].split("\n\n", 2)[2]
    assert "**not judged (1 trial)**" in checklist and "[x]" not in checklist
    assert "1 trial per arm finished." in md and "Five trials" not in md


def test_two_trials_far_from_significant_do_not_hold():
    # The paper's direction, but p near 0.7: never "holds".
    seeded, random = arm("Seeded-500", [10.0, 40.0]), arm("Random", [5.0, 35.0])
    p = mean_p(seeded, random)
    assert p > 0.5
    verdict, why = judge(seeded.mbf > random.mbf, [(seeded, random)])
    assert verdict == "not significant" and f"alpha = {ALPHA:g}" in why
    strong = arm("Seeded-500", [40.0, 40.5, 39.5])
    assert judge(True, [(strong, arm("Random", [1.0, 1.1, 0.9]))])[0] == "holds"
    assert judge(False, [(strong, arm("Random", [1.0, 1.1, 0.9]))])[0] == "does not hold"


def test_spread_finding_needs_a_significant_f_test():
    low, high = arm("Cell-S", [36.0, 36.05, 35.95]), arm("SS-S", [30.0, 40.0, 35.0])
    assert spread_p(low, high) < ALPHA
    similar = arm("Gen-S", [35.0, 37.0, 36.0])
    assert judge(True, [(arm("Cell-S", [35.5, 36.5, 36.0]), similar)], spread_p)[0] == (
        "not significant"
    )


def test_report_states_alpha_and_the_real_trial_count(tmp_path):
    _, out = write_report(make_store(tmp_path, trials=3))
    md = (out / "report.md").read_text()
    assert f"alpha = {ALPHA:g}" in md and "Welch" in md
    assert "3 trials per arm finished." in md and "Five trials" not in md
    verdicts = {f.verdict for f in build_report(make_store(tmp_path / "again", trials=3)).findings}
    assert verdicts <= {"holds", "not significant", "does not hold"}
