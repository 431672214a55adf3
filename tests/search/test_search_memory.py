"""A search's memory: estimated before it starts (a search over the bound is refused with
the estimate and the setting that lowers it), within 1.5 times of the measured peak."""

from __future__ import annotations

import json
import subprocess
import sys

from typer.testing import CliRunner

from totter.cli import app
from totter.search.config import BeamConfig, SearchConfig
from totter.search.memory import MAX_SEARCH_BYTES, estimate_bytes

#: Runs ``totter ARGS`` in a child and prints the child's peak resident memory in bytes.
PEAK = """
import json, resource, subprocess, sys
done = subprocess.run([sys.executable, "-m", "totter.cli", *json.loads(sys.argv[1])])
peak = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss * 1024
print(json.dumps({"code": done.returncode, "peak": peak}))
"""


def test_a_wide_beams_estimate_is_within_one_and_a_half_times_its_peak(tmp_path):
    width, seconds = 600, 1.5
    args = ["sprint", "--dir", str(tmp_path / "d"), "--first", "--no-progress",
            "--max-seconds", str(seconds), "--param", f"width={width}",
            "--param", f"early_width={width}", "--param", "lookaheads=1",
            "--param", "lookahead_updates=5", "--param", "periods=[5]"]  # fmt: skip
    out = subprocess.run(
        [sys.executable, "-c", PEAK, json.dumps(args)], capture_output=True, text=True, timeout=300
    )
    got = json.loads(out.stdout.strip().splitlines()[-1])
    assert got["code"] == 0, out.stderr
    params = BeamConfig(width=width, early_width=width, lookaheads=1, lookahead_updates=5,
                        periods=(5,))  # fmt: skip
    estimate = estimate_bytes(SearchConfig(params=params, max_game_seconds=seconds, first=True))
    assert estimate / 1.5 <= got["peak"] <= estimate * 1.5, (got["peak"], estimate)


def test_a_beam_too_wide_is_refused_before_any_work(tmp_path):
    d = tmp_path / "d"
    for params in (["--param", "width=100000"], ["--method", "portfolio", "--param",
                                                 'lanes=[{"early_width": 30000}]']):  # fmt: skip
        result = CliRunner().invoke(app, ["sprint", "--dir", str(d), "--no-progress", *params])
        assert result.exit_code == 2, result.output
        line = result.stderr.strip()
        assert line.startswith("error: the search would need about") and "GiB" in line, line
        assert "width" in line and len(line.splitlines()) == 1
        assert not d.exists()
    assert estimate_bytes(SearchConfig()) < MAX_SEARCH_BYTES / 20  # the defaults are far off
