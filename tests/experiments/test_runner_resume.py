import contextlib
import os
import signal
import sqlite3
import subprocess
import sys
import time

import pytest
from tests.experiments.runs import comparable, mixed_study

from totter.experiments.config import TrialConfig, parse_study
from totter.experiments.runner import (
    ReplayMismatchError,
    create_run,
    execute_run,
    run_trial,
)
from totter.experiments.store import STORE_NAME, Store, StoreError

#: Besides the three GA kinds: an arm that shares ss-seeded's seeding pools and initial
#: populations (through the store's memo).
MORE_ARMS = """\
[arms.ss-seeded-mut]
mutation_probability = 0.5
"""
EXPERIMENT_ARMS = """\
SS = "ss-seeded"
SSm = "ss-seeded-mut"
Cell = "cell-random"
Gen = "gen-keystroke"
"""


def small_study(tmp_path, evaluations=60):
    path = tmp_path / "study.toml"
    path.write_text(mixed_study("resume-check", evaluations, MORE_ARMS, EXPERIMENT_ARMS))
    return path, parse_study(path.read_text(), str(path))


def assert_resumes_to(run, ref):
    """The interrupted ``run`` has unfinished trials; resumed, it stores ``ref``."""
    with Store.open(run) as s:
        assert any(t.status != "done" for t in s.trials())
    outcome = execute_run(run, workers=1, progress=False)
    assert outcome.done == outcome.total
    with Store.open(run) as s:
        assert comparable(s) == ref


def test_run_trial_is_deterministic():
    cfg = TrialConfig(population=9, pool=18, evaluations=40, seed=5)
    a, b = run_trial(cfg), run_trial(cfg)
    assert a.best_curve == b.best_curve and a.mean_curve == b.mean_curve
    assert a.summary() == b.summary()
    assert len(a.best_curve) == 40 and a.seed_evaluations == 18
    c = run_trial(cfg.replace(seed=6))
    assert c.summary() != a.summary()


def test_workers_do_not_change_the_store(tmp_path, grouped_progress):
    _, st = small_study(tmp_path, evaluations=30)
    create_run(st, tmp_path / "w1")
    create_run(st, tmp_path / "w2")
    o1 = execute_run(tmp_path / "w1", workers=1, progress=False)
    o2 = execute_run(tmp_path / "w2", workers=2, progress=False)
    assert o1.done == o2.done == 8 and not o1.interrupted
    with Store.open(tmp_path / "w1") as a, Store.open(tmp_path / "w2") as b:
        da, db = comparable(a), comparable(b)
        a_progress = a.progress()
    # Memo included: whichever trial computed a shared result first, the memo ends the same.
    assert da == db and da["memo"]
    assert da["progress"] and a_progress == grouped_progress(tmp_path / "w1")
    # Every evaluation is stored: budget (30 per trial) and seeding (18 per seeded trial).
    assert len(da["evaluations"]) == 8 * 30 + 6 * 18
    assert len(da["history"]) == 8 * 30


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The study (100 evaluations per trial) run without interruption: (path, dump)."""
    tmp = tmp_path_factory.mktemp("reference")
    path, st = small_study(tmp, evaluations=100)
    create_run(st, tmp / "run")
    execute_run(tmp / "run", workers=2, progress=False)
    with Store.open(tmp / "run") as s:
        return path, comparable(s)


def _start(path, run_dir):
    """Run the study in a subprocess, in its own session (so its processes can be found)."""
    cmd = [sys.executable, "-m", "totter.cli", "experiment", "run", str(path)]
    cmd += ["--dir", str(run_dir), "--workers", "2", "--no-progress"]
    return subprocess.Popen(
        cmd, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE
    )


def _wait_for_evaluations(proc, run_dir, after):
    """Wait until ``after`` evaluations are stored (or the run ended)."""
    db = run_dir / STORE_NAME
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None:
        if db.exists():
            try:
                con = sqlite3.connect(db, timeout=1)
                n = con.execute("SELECT count(*) FROM evaluations").fetchone()[0]
                con.close()
            except sqlite3.OperationalError:
                n = 0
            if n >= after:
                return
        time.sleep(0.02)


def _start_and_signal(path, run_dir, sig, after):
    """Run the study in a subprocess (own process group); send ``sig`` to the group once
    ``after`` evaluations are stored. Returns (returncode, stderr)."""
    proc = _start(path, run_dir)
    try:
        _wait_for_evaluations(proc, run_dir, after)
        if proc.poll() is None:
            os.killpg(proc.pid, sig)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=30)
    return proc.returncode, err.decode()


def session_processes(session):
    """Live (not zombie) processes of a session, from /proc: the run and its workers."""
    found = []
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat") as fh:
                stat = fh.read()
        except OSError:  # ended meanwhile
            continue
        state, _ppid, _pgrp, sid = stat[stat.rindex(")") + 2 :].split()[:4]
        if int(sid) == session and state != "Z":
            found.append(int(entry))
    return found


def _signal_parent_only(path, run_dir, sig, after):
    """Start the run, send ``sig`` to its main process alone (as ``kill PID`` does) once
    ``after`` evaluations are stored, and wait up to 15 s for every process of the run to
    end. Returns (returncode, stderr, processes still alive, workers seen)."""
    proc = _start(path, run_dir)
    try:
        _wait_for_evaluations(proc, run_dir, after)
        workers = [p for p in session_processes(proc.pid) if p != proc.pid]
        assert proc.poll() is None, "the run ended before the signal"
        os.kill(proc.pid, sig)
        proc.wait(timeout=60)
        deadline = time.monotonic() + 15
        while session_processes(proc.pid) and time.monotonic() < deadline:
            time.sleep(0.1)
        left = session_processes(proc.pid)
        err = proc.stderr.read().decode() if not left else ""
    finally:
        with contextlib.suppress(ProcessLookupError):  # clean up whatever is left
            os.killpg(proc.pid, signal.SIGKILL)
        if proc.poll() is None:
            proc.wait(timeout=30)
        proc.stderr.close()
    return proc.returncode, err, left, workers


def test_resume_after_sigkill_matches_uninterrupted_run(tmp_path, reference, grouped_progress):
    path, ref = reference
    killed = tmp_path / "killed"
    code, err = _start_and_signal(path, killed, signal.SIGKILL, after=250)
    assert code == -signal.SIGKILL, err
    time.sleep(0.3)  # let any orphaned worker notice and stop
    with Store.open(killed) as s:
        assert any(t.status != "done" for t in s.trials()), "the run finished before the kill"
        assert sum(v[0] for v in s.progress().values()) >= 250
        # The kill landed between or inside batches: progress still matches evaluations.
        assert s.progress() == grouped_progress(killed)
    outcome = execute_run(killed, workers=2, progress=False)
    assert outcome.done == outcome.total == 8
    with Store.open(killed) as s:
        assert comparable(s) == ref
        assert s.progress() == grouped_progress(killed)


def test_ctrl_c_stops_cleanly_and_resume_finishes(tmp_path, reference):
    path, ref = reference
    run = tmp_path / "interrupted"
    code, err = _start_and_signal(path, run, signal.SIGINT, after=150)
    assert code == 130, err
    assert "interrupted" in err and "totter experiment resume" in err
    assert "Traceback" not in err
    assert_resumes_to(run, ref)


def test_resume_detects_a_diverging_replay(tmp_path):
    _, st = small_study(tmp_path, evaluations=20)
    st = st.with_overrides(trials=1, experiments=["x"])
    run = create_run(st, tmp_path / "run")
    with Store.open(run) as s:
        t = s.trials()[0]
        cfg = TrialConfig.from_dict(t.config)
        run_trial(cfg, store=s, trial_id=t.id)  # stores the evaluations, not the end
        s._conn.execute(
            "UPDATE evaluations SET genome = '[\"A\"]' WHERE trial_id = ? AND phase = 'budget' "
            "AND idx = 3",
            (t.id,),
        )
        with pytest.raises(ReplayMismatchError, match="diverged at budget evaluation 3"):
            run_trial(cfg, store=s, trial_id=t.id)


def test_execute_refuses_other_game_version(tmp_path):
    _, st = small_study(tmp_path, evaluations=20)
    run = create_run(st, tmp_path / "run")
    con = sqlite3.connect(run / STORE_NAME)
    con.execute("UPDATE meta SET value = 'QWOP-v0' WHERE key = 'game_version'")
    con.commit()
    con.close()
    before = (run / STORE_NAME).read_bytes()
    with pytest.raises(StoreError, match="game version QWOP-v0"):
        execute_run(run, workers=1, progress=False)
    assert (run / STORE_NAME).read_bytes() == before


linux_only = pytest.mark.skipif(not os.path.isdir("/proc/self"), reason="reads /proc")


@linux_only
@pytest.mark.slow
@pytest.mark.parametrize(
    ("sig", "exit_code"),
    [
        (signal.SIGKILL, -signal.SIGKILL),  # kill -9: the workers must notice by themselves
        (signal.SIGTERM, 128 + signal.SIGTERM),  # stops the run like Ctrl-C
    ],
    ids=["kill-9", "sigterm"],
)
def test_a_signalled_run_leaves_no_process_and_resumes(tmp_path, reference, sig, exit_code):
    path, ref = reference
    run = tmp_path / "signalled"
    code, err, left, workers = _signal_parent_only(path, run, sig, after=200)
    assert len(workers) >= 2  # two workers (and multiprocessing's resource tracker)
    assert left == [], f"processes left within seconds of {sig.name} to the run: {left}"
    assert code == exit_code, err
    if sig == signal.SIGTERM:  # a kill -9 gives the run no time to say anything
        assert "interrupted" in err and f"totter experiment resume {run}" in err
        assert "Traceback" not in err
    assert_resumes_to(run, ref)
