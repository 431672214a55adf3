"""Stored as it comes: an evaluator that reports each evaluation as it ends (a browser) has
each one committed when it ends, so ``kill -9`` or Ctrl-C in the middle of a batch loses at
most the run in flight and the resume plays none of the stored ones again. A batch
evaluator (the engine) is stored once a batch, as before.

The slow evaluator here is a plug-in added by the documented recipe (one module with
``make(settings, threads)`` and one ``register`` line), no browser needed."""

from __future__ import annotations

import os
import signal
import sqlite3
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from totter.experiments.store import STORE_NAME, Store

#: The plug-in: the engine's evaluations, each after a pause, reported one by one and
#: logged (genome text per line) so that the test sees what was played.
PLUGIN = """
import json, os, time

from totter.evaluation.registry import engine_evaluator


class SlowEvaluator:
    reports_each = True

    def __init__(self, inner):
        self.inner = inner
        self.representation = inner.representation
        self.max_updates = inner.max_updates

    def variant(self, **changes):
        return SlowEvaluator(self.inner.variant(**changes))

    def evaluate(self, genomes, on_each=None):
        out = []
        for i, genome in enumerate(genomes):
            ev = self.inner.evaluate([genome])[0]
            time.sleep(float(os.environ["SLOW_SECONDS"]))
            with open(os.environ["SLOW_LOG"], "a") as log:
                log.write(json.dumps(self.representation.to_json(genome)) + "\\n")
            out.append(ev)
            if on_each is not None:
                on_each(i, ev)
        return out


def make(settings, threads):
    return SlowEvaluator(engine_evaluator(settings, threads))
"""

#: Registers the plug-in, then runs ``totter evolve`` with the arguments given.
MAIN = """
import sys
from totter.evaluation.registry import EvaluatorKind, register
register(EvaluatorKind("slow", "slowplugin:make"))
from totter.cli import app
sys.argv = ["totter", *sys.argv[1:]]
app()
"""

EVOLVE = ("evolve", "--evaluator", "slow", "--representation", "bitmask", "--init",
          "random", "--population", "6", "--evaluations", "10", "--seed", "5",
          "--time-limit", "4")  # fmt: skip


def _start(tmp_path: Path, run: Path, log: Path, seconds: float) -> subprocess.Popen:
    (tmp_path / "slowplugin.py").write_text(textwrap.dedent(PLUGIN))
    env = dict(
        os.environ,
        SLOW_LOG=str(log),
        SLOW_SECONDS=str(seconds),
        PYTHONPATH=os.pathsep.join([str(tmp_path), os.environ.get("PYTHONPATH", "")]),
    )
    args = [*EVOLVE, "--dir", str(run), "--out", str(run.parent / f"{run.name}.json")]
    return subprocess.Popen(
        [sys.executable, "-c", MAIN, *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        env=env,
        start_new_session=True,
    )


def _played(log: Path) -> list[str]:
    return log.read_text().splitlines() if log.exists() else []


def _stored(run: Path) -> int:
    try:
        with sqlite3.connect(run / STORE_NAME, timeout=1) as con:
            return con.execute("SELECT count(*) FROM evaluations").fetchone()[0]
    except sqlite3.OperationalError:
        return 0


def _dump(run: Path) -> dict:
    with Store.open(run) as store:
        dump = store.dump()
    return {k: dump[k] for k in ("evaluations", "history", "progress")}


@pytest.fixture(scope="module")
def whole(tmp_path_factory) -> tuple[dict, list[str]]:
    """The uninterrupted run: its store and every genome it played."""
    root = tmp_path_factory.mktemp("whole")
    log = root / "played.log"
    proc = _start(root, root / "run", log, 0.0)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 0, err.decode()
    return _dump(root / "run"), _played(log)


@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGINT])
def test_a_kill_mid_batch_keeps_every_evaluation_played(tmp_path, whole, sig):
    store, every = whole
    run, log = tmp_path / "run", tmp_path / "played.log"
    proc = _start(tmp_path, run, log, 0.4)
    try:
        deadline = time.monotonic() + 60
        while len(_played(log)) < 3 and time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.02)
        assert proc.poll() is None, "the run ended before the signal"
        time.sleep(0.1)  # the third evaluation committed, the fourth in flight
        os.killpg(proc.pid, sig)
        proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=30)
    before = _played(log)
    # Still in the first batch (the initial population of 6), so a store that writes
    # once a batch would hold nothing.
    assert 3 <= len(before) < 6, before
    kept = _stored(run)
    assert kept >= 3 and kept >= len(before) - 1, (kept, before)
    # The resume plays only what was not stored, and ends as the uninterrupted run.
    log.unlink()
    resumed = _start(tmp_path, run, log, 0.0)
    _, err = resumed.communicate(timeout=120)
    assert resumed.returncode == 0, err.decode()
    assert _played(log) == every[kept:]
    assert _dump(run) == store


def test_a_batch_evaluator_is_stored_once_a_batch(monkeypatch):
    """The engine's path: one transaction per batch, rows in index order, as before."""
    from totter.evaluation import EngineEvaluator
    from totter.experiments.recording import RecordingEvaluator, reports_each

    calls = []

    class Spy:
        def add_evaluations(self, trial_id, rows, memo=()):
            calls.append([r.idx for r in rows])

        def memo_lookup(self, keys):
            return {}

    inner = EngineEvaluator("bitmask", max_updates=60)
    assert not reports_each(inner)
    rec = RecordingEvaluator(inner, "budget", trial_id=1, store=Spy())
    genomes = [["B", "D"], ["A"], ["B", "D"], ["C", "C"]]
    rec.evaluate(genomes)
    rec.evaluate(genomes[:2])
    assert calls == [[0, 1, 2, 3], [4, 5]]


def test_the_browser_evaluator_reports_each_evaluation():
    pytest.importorskip("playwright")
    from totter.browser.evaluator import BrowserEvaluator
    from totter.experiments.recording import reports_each

    assert reports_each(BrowserEvaluator("bitmask"))
