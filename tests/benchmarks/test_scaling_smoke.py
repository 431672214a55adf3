"""Smoke test of ``benchmarks/scaling.py --quick``: table, fit, plot and resumable runs."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

BENCHMARKS = Path(__file__).resolve().parents[2] / "benchmarks"


def test_quick_scaling_reports_each_width_and_writes_the_plot(bench, tmp_path):
    plot = tmp_path / "scaling.png"
    runs = tmp_path / "runs"
    args = ("--quick", "--seeds", "1", "--dir", str(runs), "--plot", str(plot), "--json")
    proc = bench("scaling.py", *args, timeout=300)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.strip().splitlines()
    res = json.loads(lines[-1])
    assert [(r["width"], r["seed"]) for r in res["rows"]] == [(4, 1), (8, 1)]
    for r in res["rows"]:
        # Head-started from the best run, every search finishes, and the curve only falls.
        assert r["first_finish_seconds"] is not None
        finishes = [s for _, s in r["curve"]]
        assert finishes == sorted(finishes, reverse=True)
        assert r["best_finish_seconds"] == finishes[-1] <= r["first_finish_seconds"]
        assert r["first_finish_updates"] <= r["engine_updates"]
        assert r["engine_updates"] >= res["budget"]
    assert any(line.startswith("width 8: first finish median") for line in lines)
    assert plot.stat().st_size > 10_000 and plot.read_bytes()[:4] == b"\x89PNG"
    assert sorted(p.name for p in runs.iterdir()) == ["w4-s1", "w8-s1"]

    # Run again on the same directory: the searches are resumed, complete, not redone.
    again = bench("scaling.py", *args, timeout=300)
    assert again.returncode == 0, again.stderr
    rows = json.loads(again.stdout.strip().splitlines()[-1])["rows"]
    for before, after in zip(res["rows"], rows, strict=True):
        assert after["wall_seconds"] < before["wall_seconds"] + 2
        del before["wall_seconds"], after["wall_seconds"]
        assert after == before

    # A directory whose search cannot be resumed is named, not a traceback.
    (runs / "w4-s1" / "checkpoint.npz").write_bytes(b"not a checkpoint")
    bad = bench("scaling.py", *args, timeout=300)
    assert bad.returncode == 2 and "error: width 4 seed 1:" in bad.stderr
    assert "Traceback" not in bad.stderr


def test_bad_arguments_are_refused(bench, tmp_path):
    for args, named in (
        (("--widths", "32,x"), "--widths"),
        (("--seeds", "-1"), "--seeds"),
        (("--budget", "0"), "--budget"),
        (("--plot", str(tmp_path / "p.txt")), "--plot"),
    ):
        proc = bench("scaling.py", *args, timeout=60)
        assert proc.returncode == 2 and named in proc.stderr, (args, proc.stderr)
        assert "Traceback" not in proc.stderr


def test_sigterm_stops_it_with_a_line_and_the_search_resumes(tmp_path):
    runs = tmp_path / "runs"
    cmd = [sys.executable, str(BENCHMARKS / "scaling.py"), "--widths", "64", "--seeds", "1"]
    cmd += ["--first", "--dir", str(runs), "--plot", str(tmp_path / "p.png")]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    checkpoint = runs / "w64-s1" / "checkpoint.npz"
    deadline = time.monotonic() + 120
    while not checkpoint.exists() and time.monotonic() < deadline:
        time.sleep(0.2)
    time.sleep(1.0)  # a few steps in
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 143, err
    assert "stopped at width 64 seed 1: the same command resumes it" in err
    assert "Traceback" not in err
    assert checkpoint.exists()
