"""``totter replay --gif`` stopped by SIGTERM or Ctrl-C while writing leaves no temporary
file and no partial video, says so in one line and exits 143 or 130."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

RUN = Path(__file__).parents[1] / "data" / "finishing-run.json"


@pytest.mark.parametrize(("sig", "code"), [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_a_signal_while_the_gif_is_written_leaves_nothing(tmp_path, sig, code):
    out = tmp_path / "run.gif"
    args = ["replay", str(RUN), "--video", str(out), "--stride", "1", "--width", "320"]
    proc = subprocess.Popen(
        [sys.executable, "-m", "totter.cli", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and proc.poll() is None:
            if any(p.name.endswith(".tmp.gif") for p in tmp_path.iterdir()):
                break
            time.sleep(0.005)
        assert proc.poll() is None, "the GIF was written before the signal"
        time.sleep(0.2)  # well inside the writing of 1589 frames
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=30)
    assert proc.returncode == code, err
    assert os.listdir(tmp_path) == [], os.listdir(tmp_path)
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert lines == ["interrupted: no video was written"], err
