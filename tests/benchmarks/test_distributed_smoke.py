"""Smoke test of ``benchmarks/distributed.py --quick --json``: evaluations and a search on Dask."""

from __future__ import annotations

import json

import pytest

pytest.importorskip("distributed", reason="the dask extra is not installed")


def test_quick_distributed_benchmark_times_the_search_on_one_and_two_workers(bench):
    proc = bench("distributed.py", "--quick", "--json", timeout=600)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.strip().splitlines()
    res = json.loads(lines[-1])
    assert res["identical"] and res["search_identical"]
    assert set(res["search_seconds_per_step"]) == {"local", "1 worker", "2 workers"}
    assert all(s > 0 for s in res["search_seconds_per_step"].values())
    per_step = res["search_seconds_per_step"]
    assert res["search_scaling_ratio"] == pytest.approx(
        per_step["1 worker"] / per_step["2 workers"]
    )
    assert any(line.startswith("search scaling ratio (1 worker / 2 workers") for line in lines)
    assert "identical search runs: yes" in lines


def test_bad_search_settings_are_refused(bench):
    proc = bench("distributed.py", "--search-width", "0", timeout=60)
    assert proc.returncode == 2 and "--search-width" in proc.stderr
