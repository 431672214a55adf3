import json
import subprocess
import sys
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[2] / "benchmarks" / "paper.py"


def test_paper_benchmark_quick(tmp_path):
    out = subprocess.run(
        [sys.executable, str(SCRIPT), "--quick", "--json", "--dir", str(tmp_path / "run")],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert out.returncode == 0, out.stderr
    lines = out.stdout.strip().splitlines()
    assert any(line.startswith("wall time:") for line in lines)
    assert any(line.startswith("engine alone:") for line in lines)
    res = json.loads(lines[-1])
    assert res["done"] == res["trials"] == 15 and res["quick"]
    assert res["evaluations_per_second"] > 0 and res["engine_evaluations_per_second"] > 0
    assert res["ratio"] > 0
