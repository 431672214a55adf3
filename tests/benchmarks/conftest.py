"""Running a benchmark script as a user would: ``python benchmarks/NAME.py ARGS``."""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import pytest

BENCHMARKS = Path(__file__).resolve().parents[2] / "benchmarks"


@pytest.fixture
def bench() -> Callable[..., subprocess.CompletedProcess]:
    """``bench("sprint.py", "--quick", timeout=600)``: the finished process, output as text."""

    def run(script: str, *args: str, timeout: float = 300) -> subprocess.CompletedProcess:
        return subprocess.run(
            [sys.executable, str(BENCHMARKS / script), *args],
            capture_output=True,
            text=True,
            timeout=timeout,
            check=False,
        )

    return run
