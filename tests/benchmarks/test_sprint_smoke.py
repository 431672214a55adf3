"""Smoke test of ``benchmarks/sprint.py --quick --json``: every arm runs and reports."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[2] / "benchmarks" / "sprint.py"


def test_quick_sprint_benchmark_reports_every_arm():
    proc = subprocess.run(
        [sys.executable, str(SCRIPT), "--quick", "--json", "--seeds", "1"],
        capture_output=True,
        text=True,
        timeout=600,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.strip().splitlines()
    assert any("human world record" in line for line in lines)
    res = json.loads(lines[-1])
    methods = {r["method"] for r in res["rows"]}
    assert {"beam", "archive", "horizon"} <= methods and len(methods) == 5
    for r in res["rows"]:
        assert r["distance"] > 0 and r["wall_seconds"] > 0
        assert (r["finish_seconds"] is None) == (not r["finished"])


def test_bad_arguments_are_refused():
    proc = subprocess.run(
        [sys.executable, str(SCRIPT), "--methods", "nope"],
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert proc.returncode == 2 and "--methods" in proc.stderr
