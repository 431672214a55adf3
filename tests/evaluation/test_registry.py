"""Evaluator kinds registered by entry point: the core names a kind, never imports it."""

from __future__ import annotations

import subprocess
import sys

import pytest

from totter.evaluation.registry import (
    EVALUATORS,
    EvaluatorKind,
    evaluator_kind,
    make_evaluator,
    missing_requirement,
    register,
)


def test_the_kinds_a_trial_can_name():
    assert tuple(EVALUATORS) == ("engine", "browser")
    assert evaluator_kind("browser").in_process and not evaluator_kind("engine").in_process
    with pytest.raises(ValueError, match=r"unknown evaluator 'chrome' \(valid: engine, browser\)"):
        evaluator_kind("chrome")


def test_a_kind_is_made_from_its_entry_point():
    from totter.experiments.config import TrialConfig

    cfg = TrialConfig(representation="bitmask", time_limit_seconds=2.0)
    ev = make_evaluator("engine", cfg, threads=1)
    assert ev.max_updates == cfg.max_updates and ev.representation.name == "bitmask"
    assert missing_requirement("engine") is None


def test_a_new_kind_is_one_register_line_and_a_missing_extra_is_named():
    kind = EvaluatorKind("elsewhere", "no_such_module:make", "no_such_module:check", extra="far")
    register(kind)
    try:
        assert missing_requirement("elsewhere") == (
            "no_such_module is not installed (pip install totter[far])"
        )
        with pytest.raises(ValueError, match="already registered"):
            register(kind)
    finally:
        del EVALUATORS["elsewhere"]


def test_the_core_does_not_import_the_browser_side_entry():
    code = (
        "import sys, totter.experiments.config, totter.experiments.gaadapter, totter.search; "
        "from totter.experiments.trial import run_trial; "
        "from totter.experiments.config import TrialConfig; "
        "run_trial(TrialConfig(representation='bitmask', evaluations=12, population=6, "
        "time_limit_seconds=0.5)); "
        "bad = sorted(m for m in sys.modules if m.startswith(('totter.browser', 'totter.web'))); "
        "assert not bad, bad"
    )
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
