"""The memory a video needs, estimated up front (``replay`` refuses one over its limit),
is within 1.5 times of the peak measured when the video is written."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from totter.render import frame_indices, video_memory_bytes

RUN = Path(__file__).parents[1] / "data" / "finishing-run.json"

#: Runs ``totter ARGS`` in a child and prints the child's peak resident memory in bytes.
PEAK = """
import json, resource, subprocess, sys
done = subprocess.run([sys.executable, "-m", "totter.cli", *json.loads(sys.argv[1])])
peak = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss * 1024
print(json.dumps({"code": done.returncode, "peak": peak}))
"""


def _peak(*args: str) -> int:
    out = subprocess.run(
        [sys.executable, "-c", PEAK, json.dumps(list(args))],
        capture_output=True,
        text=True,
        timeout=300,
    )
    got = json.loads(out.stdout.strip().splitlines()[-1])
    assert got["code"] == 0, out.stderr
    return got["peak"]


@pytest.mark.parametrize(("kind", "gif"), [("--gif", True), ("--mp4", False)])
def test_the_estimate_is_within_one_and_a_half_times_the_measured_peak(tmp_path, kind, gif):
    if not gif:
        pytest.importorskip("imageio_ffmpeg")
    stride, width = 2, 640
    out = tmp_path / "v"
    peak = _peak("replay", str(RUN), kind, str(out), "--stride", str(stride),
                 "--width", str(width))  # fmt: skip
    frames = len(frame_indices(1587, stride))
    estimate = video_memory_bytes(frames, width, width * 5 // 8, gif=gif)
    assert estimate / 1.5 <= peak <= estimate * 1.5, (peak, estimate)


def test_a_video_over_the_limit_is_refused_with_its_estimate_and_the_way_out(tmp_path):
    from typer.testing import CliRunner

    from totter.cli import app

    result = CliRunner().invoke(app, ["replay", str(RUN), "--gif", str(tmp_path / "v.gif"),
                                      "--seconds", "3600", "--stride", "1"])  # fmt: skip
    assert result.exit_code == 2
    assert "GiB of memory" in result.stderr and "--stride" in result.stderr
    assert not (tmp_path / "v.gif").exists()
