"""Smoke test of ``benchmarks/sprint.py --quick --json``: every arm runs and reports."""

from __future__ import annotations

import json


def test_quick_sprint_benchmark_reports_every_arm(bench):
    proc = bench("sprint.py", "--quick", "--json", "--seeds", "1", timeout=600)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.strip().splitlines()
    assert any("human world record" in line for line in lines)
    res = json.loads(lines[-1])
    methods = {r["method"] for r in res["rows"]}
    assert {"portfolio", "beam", "archive", "horizon"} <= methods and len(methods) == 6
    for r in res["rows"]:
        assert r["distance"] > 0 and r["wall_seconds"] > 0
        assert (r["finish_seconds"] is None) == (not r["finished"])


def test_bad_arguments_are_refused(bench):
    proc = bench("sprint.py", "--methods", "nope", timeout=60)
    assert proc.returncode == 2 and "--methods" in proc.stderr
