"""Worker processes load numpy's BLAS single-threaded; the parent's environment is kept."""

import os
import subprocess
import sys

from totter.experiments.runner import single_threaded_libraries


def _child_env(names):
    code = "import os, sys; print(' '.join(os.environ.get(n, '-') for n in sys.argv[1:]))"
    out = subprocess.run(
        [sys.executable, "-c", code, *names], capture_output=True, text=True, check=True
    )
    return out.stdout.split()


def test_children_get_one_blas_thread_and_the_environment_is_restored(monkeypatch):
    monkeypatch.delenv("OPENBLAS_NUM_THREADS", raising=False)
    monkeypatch.setenv("OMP_NUM_THREADS", "3")  # set by the user: left alone
    monkeypatch.delenv("MKL_NUM_THREADS", raising=False)
    names = ["OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"]
    with single_threaded_libraries():
        assert _child_env(names) == ["1", "3", "1"]
    assert "OPENBLAS_NUM_THREADS" not in os.environ and "MKL_NUM_THREADS" not in os.environ
    assert os.environ["OMP_NUM_THREADS"] == "3"
    assert _child_env(names) == ["-", "3", "-"]
