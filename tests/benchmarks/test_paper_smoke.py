import json


def test_paper_benchmark_quick(bench, tmp_path):
    out = bench("paper.py", "--quick", "--json", "--dir", str(tmp_path / "run"))
    assert out.returncode == 0, out.stderr
    lines = out.stdout.strip().splitlines()
    assert any(line.startswith("wall time:") for line in lines)
    assert any(line.startswith("engine alone:") for line in lines)
    # Its caches are said: the study's on (as any run), the engine-alone passes' off.
    assert any(line.startswith("prefix caches:") and "use none" in line for line in lines)
    res = json.loads(lines[-1])
    assert res["done"] == res["trials"] == 15 and res["quick"]
    assert res["evaluations_per_second"] > 0 and res["engine_evaluations_per_second"] > 0
    assert res["ratio"] > 0
    # The lanes' fill is printed beside the wall time (trials share their batches).
    wall = next(line for line in lines if line.startswith("wall time:"))
    assert "games per lock-step update" in wall
    assert 1 <= res["games_per_lane_step"] <= res["lanes"]
