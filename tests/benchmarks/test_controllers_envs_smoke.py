"""Smoke tests of benchmarks/controllers.py and benchmarks/envs.py (tiny budgets).

Only the output's shape is checked, never the figures or timings.
"""

import json

import pytest


@pytest.fixture
def run(bench):
    def lines(script, *args):
        proc = bench(script, *args)
        assert proc.returncode == 0, proc.stderr
        return proc.stdout.strip().splitlines()

    return lines


def test_controllers_benchmark_quick(run):
    pytest.importorskip("cma", reason="the cma-es arm needs the cma package (gym extra)")
    lines = run("controllers.py", "--quick", "--json", "--arms", "controller-ss,controller-cma")
    assert any(line.startswith("seed 100:") for line in lines)
    res = json.loads(lines[-1])
    assert res["quick"] is True
    assert set(res["arms"]) == {"open-loop", "controller-ss", "controller-cma"}
    for arm in res["arms"].values():
        assert arm["seeds"] == 2 and len(arm["distances"]) == 2
        assert 0 <= arm["beats_open_loop"] <= 2


def test_envs_benchmark_quick(run):
    pytest.importorskip("gymnasium", reason="the envs need the gym extra (gymnasium)")
    lines = run("envs.py", "--quick", "--json")
    assert any("steps/s" in line for line in lines[:-1])
    res = json.loads(lines[-1])
    assert {"single", "sync[4]", "native-1t[4]", "native[4]"} <= set(res["steps_per_second"])
    assert res["ratio_vs_single"]["single"] == 1.0
